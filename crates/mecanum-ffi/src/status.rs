//! What every entry point returns, and the messages written beside it.

use core::ffi::c_char;
use core::fmt::{self, Write};

/// The result of a call.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MecanumStatus {
    /// Success.
    Ok = 0,
    /// A pointer argument that must not be NULL was NULL.
    NullArgument = 1,
    /// An argument is out of its domain (not finite, an unknown controller
    /// or saturation code, memory too small or misaligned, text not UTF-8).
    InvalidArgument = 2,
    /// The scenario file could not be read or is invalid (the message is
    /// the CLI's: `file:line:column: key: problem`).
    ScenarioError = 3,
    /// A controller parameter is invalid (the message names it).
    ParameterError = 4,
    /// The control step failed: a non-finite measurement, command or
    /// state ([`crate::mecanum_controller_last_error`] says which).
    ControlError = 5,
    /// The call needs something the handle lacks: a reference for a
    /// controller built from parameters, or an output before the first step.
    NotAvailable = 6,
    /// A panic inside the library was caught (a bug: please report it).
    Panic = 7,
}

/// Writes `message` into the caller's buffer as NUL-terminated text,
/// truncated (at a character boundary) to `capacity - 1` bytes. Nothing is
/// written when `buffer` is NULL or `capacity` is 0.
pub(crate) fn write_message(buffer: *mut c_char, capacity: usize, message: fmt::Arguments<'_>) {
    if buffer.is_null() || capacity == 0 {
        return;
    }
    // SAFETY: the caller promises `capacity` writable bytes at `buffer`.
    let bytes = unsafe { core::slice::from_raw_parts_mut(buffer.cast::<u8>(), capacity) };
    let mut writer = Truncating {
        bytes,
        len: 0,
        full: false,
    };
    let _ = writer.write_fmt(message);
    let end = writer.len;
    writer.bytes[end] = 0;
}

/// A `fmt::Write` into a fixed buffer that keeps one byte for the NUL and
/// drops what does not fit, never splitting a UTF-8 character.
struct Truncating<'a> {
    bytes: &'a mut [u8],
    len: usize,
    full: bool,
}

impl Write for Truncating<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        if self.full {
            return Ok(());
        }
        let room = self.bytes.len() - 1 - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.bytes[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        if take < s.len() {
            self.full = true;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn written(capacity: usize, text: &str) -> Vec<u8> {
        let mut buffer = vec![0x55u8; capacity];
        write_message(buffer.as_mut_ptr().cast(), capacity, format_args!("{text}"));
        let end = buffer.iter().position(|&b| b == 0).expect("NUL-terminated");
        buffer.truncate(end);
        buffer
    }

    #[test]
    fn messages_are_truncated_at_a_character_boundary() {
        assert_eq!(
            written(64, "robot.mass: must be > 0"),
            b"robot.mass: must be > 0"
        );
        assert_eq!(written(4, "abcdef"), b"abc");
        // "é" is two bytes: with room for 2 bytes after "a", it does not fit whole.
        assert_eq!(written(3, "aé"), b"a");
        assert_eq!(written(1, "abc"), b"");
    }
}

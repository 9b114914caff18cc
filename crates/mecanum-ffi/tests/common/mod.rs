//! What the ABI tests share.

use mecanum_ffi::{MecanumParameters, MecanumStatus, mecanum_parameters_paper};

/// The paper's parameters of controller `kind`, through the ABI.
pub fn paper(kind: u32) -> MecanumParameters {
    let mut p = std::mem::MaybeUninit::uninit();
    // SAFETY: a writable MecanumParameters.
    assert_eq!(
        unsafe { mecanum_parameters_paper(kind, p.as_mut_ptr()) },
        MecanumStatus::Ok
    );
    // SAFETY: written on Ok.
    unsafe { p.assume_init() }
}

//! `mecanum web`: serves the browser page (`web/dist`, built by
//! `scripts/web`) on 127.0.0.1, so that a browser on this machine opens it.
//! The page is static files: any static server serves it as well.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use crate::error::CliError;

/// Arguments of `mecanum web`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The built page; by default `web/dist` here or in the source tree
    /// this binary was built from.
    #[arg(long)]
    pub dir: Option<PathBuf>,
    /// The port on 127.0.0.1 (0 takes a free one).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Seconds a client has to send its whole request head (tests shorten it).
    #[arg(long, hide = true, default_value_t = HEAD_SECONDS)]
    pub head_seconds: u64,
}

/// Runs the command: serves until Ctrl-C.
pub fn execute(args: Args) -> Result<(), CliError> {
    let dir = match args.dir {
        Some(dir) => dir,
        None => page_directory(),
    };
    if !dir.join("index.html").is_file() {
        return Err(CliError::Input(format!(
            "{}: no built page here (no index.html): build it with `bash scripts/web`, or give --dir",
            dir.display()
        )));
    }
    let listener = TcpListener::bind(("127.0.0.1", args.port)).map_err(|e| {
        CliError::Input(format!(
            "cannot serve on 127.0.0.1:{}: {e} (another server there? give --port)",
            args.port
        ))
    })?;
    let address = listener
        .local_addr()
        .map_err(|e| CliError::Failed(format!("the server's address: {e}")))?;
    println!(
        "serving the page in {} at http://{address}/ (Ctrl-C stops)",
        dir.display()
    );
    crate::interrupt::on_interrupt_say("stopped serving the page");
    // Containment is checked against the resolved directory (a symbolic
    // link inside it that points out is not followed out).
    let dir = Arc::new(
        dir.canonicalize()
            .map_err(|e| CliError::Input(format!("{}: cannot resolve: {e}", dir.display())))?,
    );
    let open = Arc::new(AtomicUsize::new(0));
    let head_time = Duration::from_secs(args.head_seconds.max(1));
    for stream in listener.incoming() {
        let stream = match stream {
            Ok(stream) => stream,
            // Out of file descriptors, or a connection reset before it was
            // taken: wait a moment instead of spinning on the error.
            Err(_) => {
                std::thread::sleep(ACCEPT_BACKOFF);
                continue;
            }
        };
        // Over the cap the connection is closed at once, unanswered.
        let Some(slot) = ConnectionSlot::take(&open) else {
            continue;
        };
        let dir = Arc::clone(&dir);
        // One short-lived thread per connection; a browser that went away
        // is not this server's failure, and a thread that cannot be started
        // closes that connection only.
        let _ = std::thread::Builder::new()
            .name("mecanum-web".into())
            .stack_size(CONNECTION_STACK_BYTES)
            .spawn(move || {
                let _slot = slot;
                let _ = serve(stream, &dir, head_time);
            });
    }
    Ok(())
}

/// Connections served at once; more are closed unanswered (the page loads
/// a dozen files).
const MAX_CONNECTIONS: usize = 32;
/// The wait after a failed `accept` (e.g. no file descriptor left).
const ACCEPT_BACKOFF: Duration = Duration::from_millis(50);
/// A connection thread's stack (it holds a 64 KB buffer at most).
const CONNECTION_STACK_BYTES: usize = 256 * 1024;
/// The time a client has to send its whole request head, by default.
const HEAD_SECONDS: u64 = 10;
/// The time one write may block, and the time a whole answer may take.
const WRITE_SECONDS: u64 = 10;
const ANSWER_SECONDS: u64 = 120;

/// One of the [`MAX_CONNECTIONS`] places, given back when dropped.
struct ConnectionSlot(Arc<AtomicUsize>);

impl ConnectionSlot {
    fn take(open: &Arc<AtomicUsize>) -> Option<ConnectionSlot> {
        open.fetch_update(Ordering::SeqCst, Ordering::SeqCst, |n| {
            (n < MAX_CONNECTIONS).then_some(n + 1)
        })
        .ok()
        .map(|_| ConnectionSlot(Arc::clone(open)))
    }
}

impl Drop for ConnectionSlot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// `web/dist` in the current directory, or in the source tree.
fn page_directory() -> PathBuf {
    let local = Path::new("web").join("dist");
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../web/dist")
}

/// The longest request head read (a GET of a file needs far less).
const MAX_HEAD_BYTES: usize = 16 * 1024;

/// Answers one request on `stream`, then closes it (`Connection: close`:
/// no keep-alive to get wrong; the page is a dozen files). The head must
/// arrive within `head_time` in all (not per read); the answer is
/// streamed from the file with [`WRITE_SECONDS`] per write and
/// [`ANSWER_SECONDS`] in all.
fn serve(mut stream: TcpStream, dir: &Path, head_time: Duration) -> std::io::Result<()> {
    let deadline = Instant::now() + head_time;
    stream.set_write_timeout(Some(Duration::from_secs(WRITE_SECONDS)))?;
    let mut head = Vec::new();
    let mut buffer = [0u8; 2048];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Ok(());
        }
        stream.set_read_timeout(Some(left))?;
        let n = stream.read(&mut buffer)?;
        if n == 0 {
            return Ok(());
        }
        if head.len() + n > MAX_HEAD_BYTES {
            return answer_text(&mut stream, 431, "the request head is over 16 KB");
        }
        head.extend_from_slice(&buffer[..n]);
    }
    let head = String::from_utf8_lossy(&head);
    let mut first = head.lines().next().unwrap_or("").split(' ');
    let (method, url) = (first.next().unwrap_or(""), first.next().unwrap_or(""));
    if method != "GET" && method != "HEAD" {
        return answer_text(&mut stream, 405, "only GET and HEAD");
    }
    let Some((path, mut file, length)) = file_of(dir, url).and_then(|path| {
        let file = std::fs::File::open(&path).ok()?;
        let length = file.metadata().ok()?.len();
        Some((path, file, length))
    }) else {
        return answer_text(&mut stream, 404, "not found");
    };
    write_head(&mut stream, 200, content_type(&path), length)?;
    if method == "HEAD" {
        return stream.flush();
    }
    // Streamed in pieces: a slow reader holds one buffer, not the file.
    let answer_deadline = Instant::now() + Duration::from_secs(ANSWER_SECONDS);
    let mut piece = vec![0u8; 64 * 1024];
    let mut left = length;
    while left > 0 {
        if Instant::now() >= answer_deadline {
            return Ok(());
        }
        let n = file.read(&mut piece)?;
        if n == 0 {
            break;
        }
        let n = n.min(usize::try_from(left).unwrap_or(usize::MAX));
        stream.write_all(&piece[..n])?;
        left -= n as u64;
    }
    stream.flush()
}

/// The status line and headers.
fn write_head(stream: &mut TcpStream, status: u16, kind: &str, length: u64) -> std::io::Result<()> {
    let reason = match status {
        200 => "OK",
        404 => "Not Found",
        405 => "Method Not Allowed",
        _ => "Request Header Fields Too Large",
    };
    write!(
        stream,
        "HTTP/1.1 {status} {reason}\r\nContent-Type: {kind}\r\nContent-Length: {length}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n"
    )
}

/// A short plain-text answer.
fn answer_text(stream: &mut TcpStream, status: u16, text: &str) -> std::io::Result<()> {
    write_head(
        stream,
        status,
        "text/plain; charset=utf-8",
        text.len() as u64,
    )?;
    stream.write_all(text.as_bytes())?;
    stream.flush()
}

/// The file a URL path names under `dir` (`/` is `index.html`); `None` for
/// a path that would leave `dir` or is not a plain relative path.
pub fn file_of(dir: &Path, url: &str) -> Option<PathBuf> {
    let path = url.split(['?', '#']).next().unwrap_or("");
    let path = percent_decoded(path)?;
    let relative = path.trim_start_matches('/');
    let relative = if relative.is_empty() || relative.ends_with('/') {
        format!("{relative}index.html")
    } else {
        relative.to_string()
    };
    let relative = Path::new(&relative);
    if !relative
        .components()
        .all(|c| matches!(c, Component::Normal(_)))
    {
        return None;
    }
    // Resolved, then held to the (resolved) directory: a symbolic link
    // inside it that points outside is not served.
    let file = dir.join(relative).canonicalize().ok()?;
    let dir = dir.canonicalize().ok()?;
    (file.starts_with(&dir) && file.is_file()).then_some(file)
}

/// `%20` and the like decoded; `None` for a malformed escape or non-UTF-8.
fn percent_decoded(text: &str) -> Option<String> {
    let bytes = text.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = text.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

fn content_type(path: &Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or("") {
        "html" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "wasm" => "application/wasm",
        "json" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "gif" => "image/gif",
        "toml" | "csv" | "md" | "txt" => "text/plain; charset=utf-8",
        _ => "application/octet-stream",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_map_to_files_inside_the_directory_only() {
        let dir = std::env::temp_dir()
            .canonicalize()
            .unwrap()
            .join(format!("mecanum-web-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("assets")).unwrap();
        std::fs::write(dir.join("index.html"), "<html>").unwrap();
        std::fs::write(dir.join("assets/a b.js"), "x").unwrap();
        assert_eq!(file_of(&dir, "/"), Some(dir.join("index.html")));
        assert_eq!(file_of(&dir, "/?x=1"), Some(dir.join("index.html")));
        assert_eq!(
            file_of(&dir, "/assets/a%20b.js"),
            Some(dir.join("assets/a b.js"))
        );
        assert_eq!(file_of(&dir, "/../index.html"), None);
        assert_eq!(file_of(&dir, "/assets/%2e%2e/%2e%2e/etc/passwd"), None);
        assert_eq!(file_of(&dir, "/assets/missing.js"), None);
        assert_eq!(file_of(&dir, "/%zz"), None);
        // A symbolic link inside the directory that points outside it.
        let outside = dir.with_extension("outside");
        std::fs::write(&outside, "secret").unwrap();
        std::os::unix::fs::symlink(&outside, dir.join("link")).unwrap();
        std::os::unix::fs::symlink(dir.join("index.html"), dir.join("inside")).unwrap();
        assert_eq!(file_of(&dir, "/link"), None);
        assert_eq!(file_of(&dir, "/inside"), Some(dir.join("index.html")));
        std::fs::remove_file(&outside).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

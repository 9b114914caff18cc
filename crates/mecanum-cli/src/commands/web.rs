//! `mecanum web`: serves the browser page (`web/dist`, built by
//! `scripts/web`) on 127.0.0.1, so that a browser on this machine opens it.
//! The page is static files: any static server serves it as well.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Component, Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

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
    let dir = Arc::new(dir);
    for stream in listener.incoming().flatten() {
        let dir = Arc::clone(&dir);
        // One short-lived thread per connection; a browser that went away
        // is not this server's failure.
        std::thread::spawn(move || {
            let _ = serve(stream, &dir);
        });
    }
    Ok(())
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
/// no keep-alive to get wrong; the page is a dozen files).
fn serve(mut stream: TcpStream, dir: &Path) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut head = Vec::new();
    let mut buffer = [0u8; 2048];
    while !head.windows(4).any(|w| w == b"\r\n\r\n") {
        let n = stream.read(&mut buffer)?;
        if n == 0 || head.len() + n > MAX_HEAD_BYTES {
            return Ok(());
        }
        head.extend_from_slice(&buffer[..n]);
    }
    let head = String::from_utf8_lossy(&head);
    let mut first = head.lines().next().unwrap_or("").split(' ');
    let (method, url) = (first.next().unwrap_or(""), first.next().unwrap_or(""));
    let (status, kind, body) = respond(dir, method, url);
    let reason = match status {
        200 => "OK",
        404 => "Not Found",
        _ => "Method Not Allowed",
    };
    write!(
        stream,
        "HTTP/1.1 {status} {reason}\r\nContent-Type: {kind}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nConnection: close\r\n\r\n",
        body.len()
    )?;
    if method != "HEAD" {
        stream.write_all(&body)?;
    }
    stream.flush()
}

/// Status, content type and body of the answer to `method url`: a file
/// under `dir`, or 404; nothing outside `dir`.
fn respond(dir: &Path, method: &str, url: &str) -> (u16, &'static str, Vec<u8>) {
    let plain = "text/plain; charset=utf-8";
    if method != "GET" && method != "HEAD" {
        return (405, plain, b"only GET and HEAD".to_vec());
    }
    match file_of(dir, url).and_then(|path| Some((content_type(&path), std::fs::read(&path).ok()?)))
    {
        Some((kind, bytes)) => (200, kind, bytes),
        None => (404, plain, b"not found".to_vec()),
    }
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
    let file = dir.join(relative);
    file.is_file().then_some(file)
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
        let dir = std::env::temp_dir().join(format!("mecanum-web-{}", std::process::id()));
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
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

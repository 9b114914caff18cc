//! `mecanum web`: serves a built page's files on 127.0.0.1 with their
//! content types, answers 404 outside it, and refuses a directory without a
//! page.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::Stdio;

mod common;
use common::{assert_refused, command, mecanum, temp_dir};

/// `GET path` on `address`: the status line, the headers and the body.
fn get(address: &str, path: &str) -> (String, String, Vec<u8>) {
    let mut stream = TcpStream::connect(address).unwrap();
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: {address}\r\nConnection: keep-alive\r\n\r\n"
    )
    .unwrap();
    let mut bytes = Vec::new();
    // The server closes the connection after its answer.
    stream.read_to_end(&mut bytes).unwrap();
    let split = bytes.windows(4).position(|w| w == b"\r\n\r\n").unwrap();
    let head = String::from_utf8_lossy(&bytes[..split]).to_string();
    let (status, headers) = head.split_once("\r\n").unwrap();
    (
        status.to_string(),
        headers.to_string(),
        bytes[split + 4..].to_vec(),
    )
}

#[test]
fn the_page_is_served_on_localhost_and_nothing_outside_it() {
    let dir = temp_dir("web");
    let page = dir.join("page");
    std::fs::create_dir_all(page.join("assets")).unwrap();
    std::fs::write(page.join("index.html"), "<!doctype html><title>t</title>").unwrap();
    std::fs::write(page.join("assets/m.wasm"), b"\0asm").unwrap();
    std::fs::write(dir.join("secret.txt"), "no").unwrap();
    let mut server = command()
        .args(["web", "--port", "0", "--dir"])
        .arg(&page)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let address = line
        .split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string();
    assert!(address.starts_with("127.0.0.1:"), "{address}");

    let (status, headers, body) = get(&address, "/");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(headers.contains("Content-Type: text/html"), "{headers}");
    assert_eq!(body, b"<!doctype html><title>t</title>");
    let (status, headers, body) = get(&address, "/assets/m.wasm");
    assert_eq!(status, "HTTP/1.1 200 OK");
    assert!(
        headers.contains("Content-Type: application/wasm"),
        "{headers}"
    );
    assert_eq!(body, b"\0asm");
    for outside in [
        "/../secret.txt",
        "/assets/%2e%2e/%2e%2e/secret.txt",
        "/missing.js",
    ] {
        let (status, _, _) = get(&address, outside);
        assert_eq!(status, "HTTP/1.1 404 Not Found", "{outside}");
    }
    server.kill().unwrap();
    let _ = server.wait();

    let o = mecanum(&["web", "--dir", "nowhere", "--port", "0"], &dir);
    assert_refused(&o, &["nowhere", "scripts/web"]);
}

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
    let (mut server, address) = serve(&page, 10);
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

/// Starts `mecanum web` on `page` with a head time of `head_seconds`; the
/// server and its address.
fn serve(page: &std::path::Path, head_seconds: u64) -> (std::process::Child, String) {
    let mut server = command()
        .args(["web", "--port", "0", "--head-seconds"])
        .arg(head_seconds.to_string())
        .arg("--dir")
        .arg(page)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let address = address_of(&mut server);
    (server, address)
}

/// The address a server started with `--port 0` printed on its first line.
fn address_of(server: &mut std::process::Child) -> String {
    let mut line = String::new();
    BufReader::new(server.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    line.split("http://")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .unwrap_or_else(|| panic!("no address in {line:?}"))
        .to_string()
}

/// Starts `mecanum web` on `dir` under `ulimit LIMIT` (`-v 16000`, `-n 12`)
/// with a head time of `head_seconds`.
fn serve_under_ulimit(
    limit: &str,
    dir: &std::path::Path,
    head_seconds: u64,
) -> std::process::Child {
    std::process::Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit {limit} && exec \"$0\" web --port 0 --head-seconds {head_seconds} --dir \"$1\""
        ))
        .arg(env!("CARGO_BIN_EXE_mecanum"))
        .arg(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Issue 34, cases 7, 8 and 23: a symbolic link out of the directory is not
/// followed, a 17 KB head gets a 431, a client that trickles its head is
/// closed when the head time is up (not per read), connections past the
/// cap are closed at once, and the server goes on serving afterwards.
#[test]
fn the_server_bounds_its_connections_and_follows_no_link_out() {
    let dir = temp_dir("web-bounds");
    let page = dir.join("page");
    std::fs::create_dir_all(&page).unwrap();
    std::fs::write(page.join("index.html"), "<p>page</p>").unwrap();
    std::fs::write(dir.join("secret.txt"), "outside").unwrap();
    std::os::unix::fs::symlink(dir.join("secret.txt"), page.join("link")).unwrap();
    let (mut server, address) = serve(&page, 2);

    assert_eq!(get(&address, "/link").0, "HTTP/1.1 404 Not Found");

    let mut stream = TcpStream::connect(&address).unwrap();
    let long = format!(
        "GET / HTTP/1.1\r\nX-Long: {}\r\n\r\n",
        "a".repeat(17 * 1024)
    );
    let _ = stream.write_all(long.as_bytes());
    let mut answer = String::new();
    let _ = stream.read_to_string(&mut answer);
    assert!(
        answer.starts_with("HTTP/1.1 431 Request Header Fields Too Large"),
        "{answer:?}"
    );

    // A byte every 300 ms: each read is quick, the head never completes.
    let began = std::time::Instant::now();
    let mut trickle = TcpStream::connect(&address).unwrap();
    let mut closed = false;
    for byte in b"GET / HTTP/1.1\r\nX-Slow: ".iter().cycle().take(40) {
        if trickle.write_all(&[*byte]).is_err() {
            closed = true;
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        trickle
            .set_read_timeout(Some(std::time::Duration::from_millis(1)))
            .unwrap();
        let mut one = [0u8; 1];
        if let Ok(0) = trickle.read(&mut one) {
            closed = true;
            break;
        }
    }
    let held = began.elapsed().as_secs_f64();
    assert!(closed, "a trickling client was held for {held:.1} s");
    assert!(
        held < 6.0,
        "a trickling client was held {held:.1} s past a 2 s head time"
    );

    // 40 idle connections: those past the cap of 32 are closed unanswered.
    let idle: Vec<TcpStream> = (0..40)
        .map(|_| TcpStream::connect(&address).unwrap())
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let refused = idle
        .iter()
        .filter(|s| {
            let mut s = *s;
            s.set_read_timeout(Some(std::time::Duration::from_millis(200)))
                .unwrap();
            matches!(s.read(&mut [0u8; 1]), Ok(0))
        })
        .count();
    assert!(
        (8..40).contains(&refused),
        "{refused} of 40 idle connections closed at once (the cap is 32)"
    );
    drop(idle);
    // The held ones time out; the server still answers.
    std::thread::sleep(std::time::Duration::from_millis(2500));
    assert_eq!(get(&address, "/").0, "HTTP/1.1 200 OK");
    assert!(server.try_wait().unwrap().is_none(), "the server exited");
    server.kill().unwrap();
    let _ = server.wait();
}

/// The server's virtual memory, kB, from /proc.
fn vm_size_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmSize:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap()
}

/// Issue 34, case 6: with its address space capped just above what it
/// holds idle (`ulimit -v`), a dozen half-open connections leave no room
/// for their threads. The connections that get none are closed; the
/// server never exits, and answers again once the others time out.
#[test]
fn a_connection_without_a_thread_is_closed_and_the_server_goes_on() {
    let dir = temp_dir("web-ulimit");
    std::fs::write(dir.join("index.html"), "<p>page</p>").unwrap();
    // Idle under a cap (glibc reserves less then than without one), then
    // capped 1 MB above that: room for about three connection threads.
    let mut probe = serve_under_ulimit(&format!("-v {}", 1 << 20), &dir, 1);
    address_of(&mut probe);
    let idle = vm_size_kb(probe.id());
    probe.kill().unwrap();
    let _ = probe.wait();
    let mut server = serve_under_ulimit(&format!("-v {}", idle + 1024), &dir, 1);
    let address = address_of(&mut server);
    let half_open: Vec<TcpStream> = (0..12)
        .map(|_| {
            let mut s = TcpStream::connect(&address).unwrap();
            let _ = s.write_all(b"GET / HTTP/1.1\r\n");
            s
        })
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(
        server.try_wait().unwrap().is_none(),
        "the server exited under the cap"
    );
    // Those that got no thread were closed at once (reset: they had sent bytes).
    let closed = half_open
        .iter()
        .filter(|s| {
            let mut s = *s;
            s.set_read_timeout(Some(std::time::Duration::from_millis(100)))
                .unwrap();
            match s.read(&mut [0u8; 1]) {
                Ok(0) => true,
                Err(e) => e.kind() == std::io::ErrorKind::ConnectionReset,
                Ok(_) => false,
            }
        })
        .count();
    assert!(
        closed >= 1,
        "every connection got a thread: the cap did not bite"
    );
    drop(half_open);
    // The held connections time out after 1 s; then a request is answered.
    let mut answered = false;
    for _ in 0..40 {
        std::thread::sleep(std::time::Duration::from_millis(250));
        let Ok(mut stream) = TcpStream::connect(&address) else {
            continue;
        };
        let _ = write!(stream, "GET / HTTP/1.1\r\n\r\n");
        let mut bytes = Vec::new();
        let _ = stream.read_to_end(&mut bytes);
        if bytes.starts_with(b"HTTP/1.1 200 OK") {
            answered = true;
            break;
        }
    }
    assert!(server.try_wait().unwrap().is_none(), "the server exited");
    assert!(answered, "the server never answered again");
    server.kill().unwrap();
    let out = server.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
}

/// The CPU seconds a process has used, from /proc (user + system).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The fields after the command name in parentheses; utime and stime
    // are the 12th and 13th of them, in clock ticks (100 a second here).
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = after.split(' ').collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// Issue 34, case 23: out of file descriptors (`ulimit -n 12`), the
/// accept loop waits instead of spinning a core, and serves again once
/// connections close.
#[test]
fn out_of_file_descriptors_the_server_waits_instead_of_spinning() {
    let dir = temp_dir("web-nofile");
    std::fs::write(dir.join("index.html"), "<p>page</p>").unwrap();
    let mut server = serve_under_ulimit("-n 12", &dir, 2);
    let address = address_of(&mut server);
    // More idle connections than descriptors: the backlog holds the rest.
    let idle: Vec<TcpStream> = (0..20)
        .map(|_| TcpStream::connect(&address).unwrap())
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(300));
    let before = cpu_seconds(server.id());
    std::thread::sleep(std::time::Duration::from_millis(1000));
    let used = cpu_seconds(server.id()) - before;
    assert!(
        used < 0.5,
        "the server used {used:.2} s of CPU in 1 s while out of descriptors"
    );
    drop(idle);
    let mut answered = false;
    for _ in 0..40 {
        std::thread::sleep(std::time::Duration::from_millis(250));
        let (status, _, _) = match std::panic::catch_unwind(|| get(&address, "/")) {
            Ok(answer) => answer,
            Err(_) => continue,
        };
        if status == "HTTP/1.1 200 OK" {
            answered = true;
            break;
        }
    }
    assert!(server.try_wait().unwrap().is_none(), "the server exited");
    assert!(answered, "the server never answered again");
    server.kill().unwrap();
    let _ = server.wait();
}

/// Issue 34, case 7: ten readers that take nothing of a 30 MB file hold a
/// buffer each, not the file (298 MB of memory before).
#[test]
fn stuck_readers_of_a_large_file_hold_a_buffer_each_not_the_file() {
    let dir = temp_dir("web-stream");
    std::fs::write(dir.join("index.html"), "<p>page</p>").unwrap();
    std::fs::write(dir.join("big.bin"), vec![7u8; 30_000_000]).unwrap();
    let (mut server, address) = serve(&dir, 10);
    let readers: Vec<TcpStream> = (0..10)
        .map(|_| {
            let mut s = TcpStream::connect(&address).unwrap();
            write!(s, "GET /big.bin HTTP/1.1\r\n\r\n").unwrap();
            s
        })
        .collect();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let status = std::fs::read_to_string(format!("/proc/{}/status", server.id())).unwrap();
    let rss_kb: u64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap();
    assert!(
        rss_kb < 60_000,
        "{rss_kb} kB resident with 10 stuck readers"
    );
    drop(readers);
    server.kill().unwrap();
    let _ = server.wait();
}

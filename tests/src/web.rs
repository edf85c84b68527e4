//! A real browser for the tests: Debian's `chromium`, headless, driven over
//! the W3C WebDriver protocol by Debian's `chromedriver`, and a small
//! HTTP/1.1 client (std only) for that protocol and for the monitor's
//! `/metrics` and `/frames`. Both packages are installed by the test command
//! (`scripts/test-all.sh`); a test without them fails and says what to install.

use serde_json::{json, Value};
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A response: status code and body.
#[derive(Debug, Clone)]
pub struct Response {
    pub status: u16,
    pub body: Vec<u8>,
}

impl Response {
    pub fn text(&self) -> String {
        String::from_utf8_lossy(&self.body).into_owned()
    }
}

/// One HTTP/1.1 request to `url` (`http://HOST:PORT/PATH`), `Connection: close`.
pub fn request(method: &str, url: &str, body: Option<&Value>) -> std::io::Result<Response> {
    let rest = url.strip_prefix("http://").ok_or_else(|| std::io::Error::other(format!("not an http URL: {url}")))?;
    let (host, path) = rest.split_once('/').map_or((rest, "/".to_string()), |(h, p)| (h, format!("/{p}")));
    let mut stream = TcpStream::connect(host)?;
    stream.set_read_timeout(Some(Duration::from_secs(60)))?;
    let payload = body.map(|b| b.to_string()).unwrap_or_default();
    let mut head = format!("{method} {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n");
    if body.is_some() {
        head.push_str(&format!("Content-Type: application/json\r\nContent-Length: {}\r\n", payload.len()));
    }
    head.push_str("\r\n");
    stream.write_all(head.as_bytes())?;
    stream.write_all(payload.as_bytes())?;
    // Read until the response is complete: chromedriver keeps the connection
    // open after its answer, whatever `Connection: close` asked.
    let mut raw = Vec::new();
    let mut buf = [0u8; 16384];
    loop {
        if complete(&raw) {
            break;
        }
        let n = stream.read(&mut buf)?;
        if n == 0 {
            break;
        }
        raw.extend_from_slice(&buf[..n]);
    }
    parse_response(&raw).ok_or_else(|| std::io::Error::other(format!("bad HTTP response from {url}")))
}

/// Whether `raw` holds a whole response: its headers and the body they announce.
fn complete(raw: &[u8]) -> bool {
    let Some(end) = raw.windows(4).position(|w| w == b"\r\n\r\n") else { return false };
    let head = std::str::from_utf8(&raw[..end]).unwrap_or("");
    let body = &raw[end + 4..];
    if let Some(len) = header(head, "content-length") {
        return len.trim().parse::<usize>().is_ok_and(|n| body.len() >= n);
    }
    if is_chunked(head) {
        return dechunk(body).is_some();
    }
    false
}

/// The value of header `name` (any case) in a response head.
fn header<'a>(head: &'a str, name: &str) -> Option<&'a str> {
    head.lines().skip(1).find_map(|l| {
        let (k, v) = l.split_once(':')?;
        k.trim().eq_ignore_ascii_case(name).then_some(v.trim())
    })
}

fn is_chunked(head: &str) -> bool {
    header(head, "transfer-encoding").is_some_and(|v| v.to_ascii_lowercase().contains("chunked"))
}

/// A chunked body's data, or None while its last (empty) chunk has not come.
fn dechunk(mut rest: &[u8]) -> Option<Vec<u8>> {
    let mut out = Vec::new();
    loop {
        let line_end = rest.windows(2).position(|w| w == b"\r\n")?;
        let size = std::str::from_utf8(&rest[..line_end]).ok()?.split(';').next()?.trim();
        let size = usize::from_str_radix(size, 16).ok()?;
        rest = &rest[line_end + 2..];
        if size == 0 {
            return Some(out);
        }
        out.extend_from_slice(rest.get(..size)?);
        rest = rest.get(size + 2..)?;
    }
}

pub fn get(url: &str) -> std::io::Result<Response> {
    request("GET", url, None)
}

fn parse_response(raw: &[u8]) -> Option<Response> {
    let end = raw.windows(4).position(|w| w == b"\r\n\r\n")?;
    let head = std::str::from_utf8(&raw[..end]).ok()?;
    let status = head.split_whitespace().nth(1)?.parse().ok()?;
    let body = &raw[end + 4..];
    let body = if is_chunked(head) { dechunk(body)? } else { body.to_vec() };
    Some(Response { status, body })
}

/// Where Debian puts them (packages `chromium` and `chromium-driver`).
pub const CHROMIUM: &str = "/usr/bin/chromium";
pub const CHROMEDRIVER: &str = "/usr/bin/chromedriver";

/// A headless Chromium session, driven by its own chromedriver.
pub struct Browser {
    driver: Child,
    base: String,
    session: String,
    _profile: tempfile::TempDir,
}

impl Browser {
    /// Starts chromedriver on a free port and a headless Chromium through it.
    pub fn start(logs: &Path) -> Browser {
        for (bin, package) in [(CHROMIUM, "chromium"), (CHROMEDRIVER, "chromium-driver")] {
            assert!(
                Path::new(bin).is_file(),
                "{bin} is missing: install Debian's {package} (apt-get install chromium chromium-driver; scripts/test-all.sh does)"
            );
        }
        std::fs::create_dir_all(logs).unwrap();
        let port = hri_broker::processes::free_port();
        let log = std::fs::File::create(logs.join("chromedriver.log")).unwrap();
        let mut driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("chromedriver starts");
        assert!(hri_broker::processes::wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
        let base = format!("http://127.0.0.1:{port}");
        let profile = tempfile::tempdir().unwrap();
        // The flags this machine needs: no sandbox as root, no GPU, and none
        // of Chromium's own connections to the outside (refused here).
        let args = [
            "--headless=new".to_string(),
            "--no-sandbox".into(),
            "--disable-gpu".into(),
            "--disable-dev-shm-usage".into(),
            "--disable-quic".into(),
            "--no-first-run".into(),
            "--disable-background-networking".into(),
            "--disable-component-update".into(),
            "--disable-sync".into(),
            "--window-size=1400,1100".into(),
            format!("--user-data-dir={}", profile.path().display()),
        ];
        let caps = json!({ "capabilities": { "alwaysMatch": {
            "browserName": "chrome",
            "goog:chromeOptions": { "binary": CHROMIUM, "args": args }
        }}});
        let mut reply = None;
        // chromedriver may answer before it is ready to start a browser.
        for _ in 0..20 {
            if let Ok(r) = request("POST", &format!("{base}/session"), Some(&caps)) {
                if r.status == 200 {
                    reply = Some(r);
                    break;
                }
                eprintln!("chromedriver: {} {}", r.status, r.text());
            }
            std::thread::sleep(Duration::from_millis(500));
        }
        let Some(reply) = reply else {
            let _ = driver.kill();
            panic!("chromedriver did not start a headless chromium: see {}", logs.join("chromedriver.log").display());
        };
        let reply: Value = serde_json::from_slice(&reply.body).unwrap();
        let session = reply["value"]["sessionId"].as_str().expect("a session id").to_string();
        Browser { driver, base, session, _profile: profile }
    }

    fn call(&self, method: &str, path: &str, body: Option<Value>) -> Value {
        let url = format!("{}/session/{}{path}", self.base, self.session);
        let r = request(method, &url, body.as_ref()).unwrap_or_else(|e| panic!("{method} {path}: {e}"));
        let v: Value = serde_json::from_slice(&r.body).unwrap_or(Value::Null);
        assert_eq!(r.status, 200, "{method} {path}: {}", r.text());
        v["value"].clone()
    }

    pub fn open(&self, url: &str) {
        self.call("POST", "/url", Some(json!({ "url": url })));
    }

    /// Runs `script` (a function body) in the page and returns its value.
    pub fn eval(&self, script: &str) -> Value {
        self.call("POST", "/execute/sync", Some(json!({ "script": script, "args": [] })))
    }

    /// Polls `script` until `ok` holds for its value, or panics after `timeout`.
    pub fn wait_for(&self, what: &str, timeout: Duration, script: &str, ok: impl Fn(&Value) -> bool) -> Value {
        let started = Instant::now();
        loop {
            let v = self.eval(script);
            if ok(&v) {
                return v;
            }
            assert!(started.elapsed() < timeout, "the page never showed {what} in {timeout:?}; last: {v}");
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    /// The page as a PNG, written to `path`.
    pub fn screenshot(&self, path: &Path) -> PathBuf {
        use base64::Engine;
        let b64 = self.call("GET", "/screenshot", None);
        let png = base64::engine::general_purpose::STANDARD.decode(b64.as_str().expect("base64")).unwrap();
        std::fs::write(path, png).unwrap();
        path.to_path_buf()
    }
}

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = request("DELETE", &format!("{}/session/{}", self.base, self.session), None);
        let _ = self.driver.kill();
        let _ = self.driver.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunked_and_plain_responses_parse() {
        let plain = parse_response(b"HTTP/1.1 404 Not Found\r\ncontent-length: 3\r\n\r\nno\n").unwrap();
        assert_eq!((plain.status, plain.text().as_str()), (404, "no\n"));
        let chunked = parse_response(
            b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n4\r\nab\r\n\r\n3\r\ncde\r\n0\r\n\r\n",
        )
        .unwrap();
        assert_eq!(chunked.text(), "ab\r\ncde");
        assert!(complete(b"HTTP/1.1 200 OK\r\nContent-Length: 2\r\n\r\nok"));
        assert!(!complete(b"HTTP/1.1 200 OK\r\nContent-Length: 3\r\n\r\nok"));
        assert!(!complete(b"HTTP/1.1 200 OK\r\nTransfer-Encoding: chunked\r\n\r\n2\r\nok\r\n"));
        // A chunk whose data ends in "0\r\n" is not the end.
        assert!(!complete(b"HTTP/1.1 200 OK\r\ntransfer-encoding: Chunked\r\n\r\n3\r\nx0\r\n\r\n"));
        assert!(complete(b"HTTP/1.1 200 OK\r\ntransfer-encoding: Chunked\r\n\r\n3\r\nx0\r\n\r\n0\r\n\r\n"));
    }
}

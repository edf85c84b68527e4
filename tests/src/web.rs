//! A real browser for the tests: Debian's `chromium`, headless, driven over
//! the W3C WebDriver protocol by Debian's `chromedriver`, and an HTTP
//! client (`ureq`) for that protocol and for the monitor's `/metrics` and
//! `/frames`. Both packages are installed by the test command
//! (`scripts/test-all.sh`); a test without them fails and says what to install.

use serde_json::{json, Value};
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

/// The largest body read: a screenshot of the page as base64 is a few MB.
const MAX_BODY: u64 = 64 << 20;

/// One client for every request (it keeps their connections).
static AGENT: std::sync::LazyLock<ureq::Agent> = std::sync::LazyLock::new(|| {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(60)))
        .build()
        .into()
});

/// One HTTP request to `url`, with `body` as JSON; any status is a response
/// (a test reads the 4xx it expects), a connection that fails is an error.
pub fn request(method: &str, url: &str, body: Option<&Value>) -> std::io::Result<Response> {
    let agent = &*AGENT;
    let io = |e: ureq::Error| std::io::Error::other(format!("{method} {url}: {e}"));
    let payload = body.map(|b| b.to_string());
    let mut response = match (method, payload) {
        ("GET", None) => agent.get(url).call(),
        ("DELETE", None) => agent.delete(url).call(),
        ("POST", Some(p)) => agent.post(url).header("Content-Type", "application/json").send(p.as_str()),
        ("POST", None) => agent.post(url).send_empty(),
        (m, _) => return Err(std::io::Error::other(format!("{m} with this body is not a request the tests make"))),
    }
    .map_err(io)?;
    let status = response.status().as_u16();
    let body = response.body_mut().with_config().limit(MAX_BODY).read_to_vec().map_err(io)?;
    Ok(Response { status, body })
}

pub fn get(url: &str) -> std::io::Result<Response> {
    request("GET", url, None)
}

/// The browser's window: a laptop's (the page must fit its width).
pub const LAPTOP_WINDOW: (u32, u32) = (1280, 1000);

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
        let port = hri_launcher::processes::free_port();
        let log = std::fs::File::create(logs.join("chromedriver.log")).unwrap();
        let mut driver = Command::new(CHROMEDRIVER)
            .arg(format!("--port={port}"))
            .stdout(Stdio::null())
            .stderr(log)
            .spawn()
            .expect("chromedriver starts");
        assert!(hri_launcher::processes::wait_for_port(&format!("127.0.0.1:{port}"), Duration::from_secs(20)));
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
            format!("--window-size={},{}", LAPTOP_WINDOW.0, LAPTOP_WINDOW.1),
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

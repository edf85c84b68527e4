//! The README's screenshot of the fleet's page: opens the page in headless
//! Chromium (1280 px wide, a laptop's window), waits until every robot, the
//! replay service and the learner are up and the learner has reported two
//! phases, and writes the page as a PNG. Run it beside the main job:
//!
//!   cargo run --bin hri-fleet &
//!   cargo run -p hri-tests --example monitor_screenshot -- http://127.0.0.1:9180/ docs/images/monitor.png

use hri_tests::web::Browser;
use std::path::PathBuf;
use std::time::Duration;

fn main() {
    let mut args = std::env::args().skip(1);
    let (Some(url), Some(out)) = (args.next(), args.next().map(PathBuf::from)) else {
        eprintln!("usage: monitor_screenshot URL OUT.png");
        std::process::exit(2);
    };
    let logs = std::env::temp_dir().join("hri-monitor-screenshot");
    let browser = Browser::start(&logs);
    browser.open(&url);
    let every_part_up = "const up = id => document.getElementById(id).textContent === 'up';
        const rows = [...document.querySelectorAll('#robots tbody tr')];
        const phases = document.querySelectorAll('#chart-accuracy circle').length / 2;
        return rows.length > 0 && rows.every(r => r.dataset.up === 'true') && up('learner-state')
            && up('replay-state') && phases >= 2";
    browser.wait_for("every part up after two phases", Duration::from_secs(120), every_part_up, |v| v == true);
    browser.screenshot(&out);
    println!("wrote {}", out.display());
}

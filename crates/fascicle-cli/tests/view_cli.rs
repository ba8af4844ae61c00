//! `fascicle view` without a browser: its errors on bad targets, the self-contained page, and
//! the server's answers over plain HTTP (the page itself is tested in Chromium, tests/browser).

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Command, Stdio};

use common::{fascicle, ok};

#[test]
fn bad_targets_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let r = fascicle(d, &["view", "missing"]);
    assert_eq!(r.code, 1);
    assert!(
        r.stderr.contains("no such run folder or surface file"),
        "{}",
        r.stderr
    );
    std::fs::create_dir(d.join("empty")).unwrap();
    let r = fascicle(d, &["view", "empty"]);
    assert_eq!(r.code, 1);
    assert!(r.stderr.contains("not a run folder"), "{}", r.stderr);
    // Garbage is refused before any address is printed.
    std::fs::write(d.join("junk.stl"), b"solid x\nfacet normal 0 0 nan\n").unwrap();
    let r = fascicle(d, &["view", "junk.stl", "--port", "0"]);
    assert_eq!(r.code, 1, "{}", r.stdout);
    assert!(!r.stdout.contains("http://"), "{}", r.stdout);
    assert!(r.stderr.contains("junk.stl"), "{}", r.stderr);
}

#[test]
fn the_html_page_holds_the_scene_and_no_address() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(d, &["phantom", "cylinder", "-o", "cyl.stl", "-q"]);
    ok(d, &["view", "cyl.stl", "--html", "page.html", "-q"]);
    let (html, scene) = page_scene(&d.join("page.html"));
    let regions = scene["surface"]["regions"].as_array().unwrap();
    let count = |c: u64| regions.iter().filter(|r| r.as_u64() == Some(c)).count();
    // auto's caps: one origin head and the insertion, the rest free.
    assert!(count(1) > 0 && count(5) > 0 && count(0) > count(1) + count(5));
    assert_eq!(count(2) + count(3) + count(4), 0);
    assert_eq!(
        scene["surface"]["triangles"].as_array().unwrap().len(),
        3 * regions.len()
    );
    assert!(!html.contains("http://127.0.0.1"));
    let again = fascicle(d, &["view", "cyl.stl", "--html", "page.html"]);
    assert_eq!(again.code, 1, "an existing page needs --force");
}

#[test]
fn a_run_folders_page_has_the_muscle_lengths_of_its_vtp_without_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = [
        "run",
        "--phantom",
        "cylinder",
        "--resolution",
        "12",
        "--seeds",
        "40",
        "--tendon",
        "plane:z>=80",
        "-o",
        "out",
        "-q",
    ];
    ok(d, &run);
    std::fs::remove_file(d.join("out/fascicles.csv")).unwrap();
    ok(d, &["view", "out", "--html", "page.html", "-q"]);
    let (_, scene) = page_scene(&d.join("page.html"));
    let muscle = scene["lines"]["muscle_length_mm"].as_array().unwrap();
    assert!(!muscle.is_empty());
    // Straight fascicles down the cylinder, the top 20 mm tendon: 80 mm of muscle each.
    for m in muscle {
        assert!((m.as_f64().unwrap() - 80.0).abs() < 0.05, "{m}");
    }
}

/// A --html page's text and the scene embedded in it.
fn page_scene(path: &std::path::Path) -> (String, serde_json::Value) {
    let html = std::fs::read_to_string(path).unwrap();
    let start = html
        .find("<script id=\"scene\" type=\"application/json\">")
        .unwrap();
    let json = &html[start..];
    let json = &json[json.find('>').unwrap() + 1..json.find("</script>").unwrap()];
    let scene = serde_json::from_str(json).unwrap();
    (html, scene)
}

/// One HTTP/1.0 request (a plain body, no chunks) to 127.0.0.1:`port`: status code and body.
fn request(port: u16, method: &str, path: &str, body: &[u8]) -> (u16, Vec<u8>) {
    let mut s = TcpStream::connect(("127.0.0.1", port)).unwrap();
    write!(
        s,
        "{method} {path} HTTP/1.0\r\nHost: 127.0.0.1:{port}\r\nContent-Length: {}\r\n\r\n",
        body.len()
    )
    .unwrap();
    s.write_all(body).unwrap();
    let mut out = Vec::new();
    s.read_to_end(&mut out).unwrap();
    let text = String::from_utf8_lossy(&out);
    let code = text[9..12].parse().unwrap();
    let at = text.find("\r\n\r\n").unwrap() + 4;
    (code, out[at..].to_vec())
}

/// A child process killed when the test ends, failed or not.
struct Killed(std::process::Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn save_writes_the_painting_that_a_run_reads() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(d, &["phantom", "cylinder", "-o", "cyl.stl", "-q"]);
    let mut child = Killed(
        Command::new(env!("CARGO_BIN_EXE_fascicle"))
            .args(["view", "cyl.stl", "--port", "0", "--save-to", "paint"])
            .current_dir(d)
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let mut lines = BufReader::new(child.0.stdout.take().unwrap()).lines();
    let address = lines
        .find_map(|l| {
            let l = l.ok()?;
            l.split_whitespace()
                .find(|w| w.starts_with("http://"))
                .map(String::from)
        })
        .unwrap();
    let rest = address.trim_start_matches("http://127.0.0.1:");
    let (port, path) = rest.split_once('/').unwrap();
    let port: u16 = port.parse().unwrap();
    let base = format!("/{path}");
    let (code, scene) = request(port, "GET", &format!("{base}scene.json"), b"");
    assert_eq!(code, 200);
    let scene: serde_json::Value = serde_json::from_slice(&scene).unwrap();
    // Swap auto's caps: the origin at the bottom, the insertion at the top.
    let codes: Vec<u8> = scene["surface"]["regions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| match r.as_u64() {
            Some(1) => 5,
            Some(5) => 1,
            _ => 0,
        })
        .collect();
    let (code, body) = request(port, "POST", &format!("{base}save"), &codes);
    assert_eq!(code, 200, "{}", String::from_utf8_lossy(&body));
    let saved: serde_json::Value = serde_json::from_slice(&body).unwrap();
    let command = saved["command"].as_str().unwrap();
    assert!(
        command.contains(
            "paint/painted.obj --origin group:origin-1 --insertion group:insertion -o paint/run-1"
        ),
        "{command}"
    );
    let (code, _) = request(port, "GET", "/scene.json", b"");
    assert_eq!(code, 403);
    drop(child);
    // The saved surface runs with the painted regions as its attachments.
    let run = ok(
        d,
        &[
            "run",
            "paint/painted.obj",
            "--origin",
            "group:origin-1",
            "--insertion",
            "group:insertion",
            "-o",
            "out",
            "--seeds",
            "50",
            "--json",
        ],
    );
    let report = run.json();
    let faces = |c: u8| codes.iter().filter(|&&x| x == c).count() as u64;
    let attach = &report["attach"];
    assert_eq!(attach["origin_faces"].as_u64(), Some(faces(1)));
    assert_eq!(attach["insertion_faces"].as_u64(), Some(faces(5)));
}

//! Files in and out, safely: a command writes all its files or none new;
//! an output that exists as anything but a regular file (a directory, a
//! symbolic link, a FIFO, a socket, a device) is refused before any work;
//! inputs must be regular files within the size limit (a FIFO or /dev/zero
//! is refused at once, not read); a scene's library files must lie inside
//! its directory.

mod common;
use common::{fresh_dir, listing, scene_path};
use std::os::unix::fs::FileTypeExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `grasp args`, killed (and the test failed) after 60 s: a command
/// that opens a FIFO would hang. Its (exit code, stdout, stderr).
fn grasp(args: &[&str]) -> (i32, String, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_grasp"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("grasp {args:?} did not finish in 60 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().unwrap().success();
    assert!(ok, "mkfifo {}", path.display());
}

/// The demo's sequence, written by `grasp run` into `dir`.
fn demo_sequence(dir: &Path) -> PathBuf {
    let (code, _, err) = grasp(&["run", "-o", s(dir)]);
    assert_eq!(code, 0, "{err}");
    dir.join("right.seq.ron")
}

#[test]
fn a_directory_where_the_report_goes_stops_the_run_before_it_writes_anything() {
    let out = fresh_dir("report-dir").join("out");
    std::fs::create_dir_all(out.join("report.ron")).unwrap();
    let (code, stdout, err) = grasp(&["run", "-o", s(&out), "--json", "--gltf"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("report.ron: is a directory; an output must be a regular file or absent"),
        "{err}"
    );
    assert!(stdout.is_empty(), "refused before the run: {stdout}");
    assert_eq!(listing(&out), ["report.ron"], "no sequence, glb, json or temporary");
}

#[test]
fn a_directory_where_a_later_sequence_goes_leaves_the_earlier_files_untouched() {
    let out = fresh_dir("seq-dir").join("out");
    std::fs::create_dir_all(out.join("left_small.seq.ron")).unwrap();
    std::fs::write(out.join("report.ron"), "old report").unwrap();
    let (code, _, err) = grasp(&["run", &scene_path("two_hands.ron"), "-o", s(&out)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("left_small.seq.ron: is a directory"), "{err}");
    assert_eq!(listing(&out), ["left_small.seq.ron", "report.ron"]);
    assert_eq!(std::fs::read_to_string(out.join("report.ron")).unwrap(), "old report");
    // The same run into a clean directory writes every file and nothing else.
    let out = fresh_dir("seq-ok").join("out");
    let (code, _, err) = grasp(&["run", &scene_path("two_hands.ron"), "-o", s(&out), "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        listing(&out),
        ["left_small.seq.ron", "report.json", "report.ron", "right.seq.ron"]
    );
}

#[test]
fn an_output_directory_that_is_a_file_is_refused() {
    let d = fresh_dir("out-file");
    std::fs::write(d.join("out"), "a file").unwrap();
    let (code, _, err) = grasp(&["run", "-o", s(&d.join("out"))]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("out: is a regular file, not a directory"), "{err}");
    assert_eq!(std::fs::read_to_string(d.join("out")).unwrap(), "a file");
}

#[test]
fn links_fifos_and_sockets_are_refused_as_outputs_and_left_as_they_are() {
    let d = fresh_dir("special-out");
    let seq = demo_sequence(&d.join("demo"));
    // A link to standard output, a link to a regular file, a FIFO, a socket.
    std::os::unix::fs::symlink("/proc/self/fd/1", d.join("stdout.glb")).unwrap();
    std::fs::write(d.join("target.png"), "kept").unwrap();
    std::os::unix::fs::symlink(d.join("target.png"), d.join("link.png")).unwrap();
    mkfifo(&d.join("fifo.ron"));
    let _socket = std::os::unix::net::UnixListener::bind(d.join("socket.bvh")).unwrap();
    let cases: [(&[&str], &str, &str); 4] = [
        (&["export", s(&seq), "-o"], "stdout.glb", "a symbolic link"),
        (&["render", s(&seq), "-o"], "link.png", "a symbolic link"),
        (&["stretch", s(&seq), "--fps", "10", "-o"], "fifo.ron", "a FIFO"),
        (&["export", s(&seq), "-o"], "socket.bvh", "a socket"),
    ];
    for (args, name, kind) in cases {
        let target = d.join(name);
        let mut all = args.to_vec();
        all.push(s(&target));
        let (code, stdout, err) = grasp(&all);
        assert_eq!(code, 2, "{name}: {err}");
        assert!(
            err.contains(&format!(
                "{name}: is {kind}; an output must be a regular file or absent"
            )),
            "{name}: {err}"
        );
        assert!(stdout.is_empty(), "{name}: nothing on standard output: {stdout:?}");
    }
    let meta = |n: &str| std::fs::symlink_metadata(d.join(n)).unwrap().file_type();
    assert!(meta("stdout.glb").is_symlink() && meta("link.png").is_symlink());
    assert!(meta("fifo.ron").is_fifo() && meta("socket.bvh").is_socket());
    assert_eq!(std::fs::read_to_string(d.join("target.png")).unwrap(), "kept");
    assert_eq!(
        listing(&d),
        ["demo", "fifo.ron", "link.png", "socket.bvh", "stdout.glb", "target.png"],
        "no temporary left"
    );
}

#[test]
fn fifos_devices_and_directories_are_refused_as_inputs_without_reading_them() {
    let d = fresh_dir("special-in");
    mkfifo(&d.join("fifo.ron"));
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.ron")).unwrap();
    let fifo = d.join("fifo.ron");
    let zero = d.join("zero.ron");
    let png = d.join("x.png");
    let demo = scene_path("lift_steel_cylinder.ron");
    let cases: [(Vec<&str>, &str); 6] = [
        (
            vec!["check", s(&fifo)],
            "fifo.ron: is a FIFO; an input must be a regular file",
        ),
        (
            vec!["run", s(&zero), "-o", s(&d)],
            "zero.ron: is a character device; an input must be a regular file",
        ),
        (vec!["sample", s(&fifo), "--time", "0"], "fifo.ron: is a FIFO"),
        (
            vec!["render", s(&zero), "-o", s(&png)],
            "zero.ron: is a character device",
        ),
        (vec!["check", &demo, "--knowledge", s(&fifo)], "fifo.ron: is a FIFO"),
        (
            vec!["explain", s(&d)],
            "is a directory; an input must be a regular file",
        ),
    ];
    for (args, message) in cases {
        let started = Instant::now();
        let (code, _, err) = grasp(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "{args:?} took {:?}",
            started.elapsed()
        );
    }
    assert_eq!(listing(&d), ["fifo.ron", "zero.ron"], "nothing written");
}

#[test]
fn an_input_over_the_size_limit_is_refused_with_the_limit() {
    let d = fresh_dir("big");
    let scene = d.join("big.ron");
    let text = std::fs::read(scene_path("lift_steel_cylinder.ron")).unwrap();
    std::fs::write(&scene, &text).unwrap();
    // A valid scene followed by spaces to one byte past the limit.
    let f = std::fs::OpenOptions::new().write(true).open(&scene).unwrap();
    f.set_len(grasp::io::MAX_INPUT_BYTES + 1).unwrap();
    let (code, _, err) = grasp(&["check", s(&scene)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("big.ron: is larger than the input limit of 64 MiB (67108864 bytes)"),
        "{err}"
    );
}

/// The demo scene, in `dir`, naming `knowledge` as its knowledge base.
fn scene_naming(dir: &Path, knowledge: &str) -> PathBuf {
    let text = std::fs::read_to_string(scene_path("lift_steel_cylinder.ron"))
        .unwrap()
        .replacen(
            "    apex_height_m: 0.25,",
            &format!("    apex_height_m: 0.25,\n    knowledge: {knowledge:?},"),
            1,
        );
    let path = dir.join("scene.ron");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_scenes_library_files_must_lie_inside_its_directory() {
    let d = fresh_dir("libs");
    // A secret outside the scene's directory, reached by `..` and by a link.
    std::fs::write(d.join("secret.ron"), "hunter2").unwrap();
    let scenes = d.join("scenes");
    std::fs::create_dir_all(scenes.join("rules")).unwrap();
    std::os::unix::fs::symlink(d.join("secret.ron"), scenes.join("rules/link.ron")).unwrap();
    for name in [
        "../secret.ron",
        "rules/link.ron",
        "rules/../../secret.ron",
        "/etc/hostname",
    ] {
        let scene = scene_naming(&scenes, name);
        let out = d.join("out");
        for args in [
            vec!["check", s(&scene)],
            vec!["explain", s(&scene)],
            vec!["run", s(&scene), "-o", s(&out)],
        ] {
            let (code, _, err) = grasp(&args);
            assert_eq!(code, 2, "{name}: {err}");
            assert!(
                err.contains(&format!(
                    "scene.ron: knowledge: {name:?} lies outside the scene's directory"
                )),
                "{name}: {err}"
            );
            assert!(err.contains("give others with --knowledge"), "{err}");
            assert!(!err.contains("hunter2"), "{err}");
        }
    }
    assert!(!d.join("out").exists());
    // Inside it (a subdirectory too) the file is read; outside it, given
    // on the command line, too.
    std::fs::write(scenes.join("rules/mine.ron"), grasp::knowledge::DEFAULT_KNOWLEDGE).unwrap();
    let scene = scene_naming(&scenes, "rules/../rules/mine.ron");
    let (code, stdout, err) = grasp(&["check", s(&scene)]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("ok (1 hands, 1 objects)"), "{stdout}");
    std::fs::write(d.join("outside.ron"), grasp::knowledge::DEFAULT_KNOWLEDGE).unwrap();
    let scene = scene_naming(&scenes, "../secret.ron");
    let (code, _, err) = grasp(&["check", s(&scene), "--knowledge", s(&d.join("outside.ron"))]);
    assert_eq!(code, 0, "{err}");
    // A missing one is named as before, by the path the scene gives.
    let scene = scene_naming(&scenes, "absent.ron");
    let (code, _, err) = grasp(&["check", s(&scene)]);
    assert_eq!(code, 2);
    assert!(
        err.contains(&format!("{}: No such file", s(&scenes.join("absent.ron")))),
        "{err}"
    );
}

#[test]
fn write_atomic_replaces_a_regular_file_and_refuses_the_rest() {
    let d = fresh_dir("write-atomic");
    grasp::io::write_atomic(&d.join("a/b.txt"), b"one").unwrap();
    grasp::io::write_atomic(&d.join("a/b.txt"), b"two").unwrap();
    assert_eq!(std::fs::read_to_string(d.join("a/b.txt")).unwrap(), "two");
    std::os::unix::fs::symlink(d.join("a/b.txt"), d.join("link")).unwrap();
    let e = grasp::io::write_atomic(&d.join("link"), b"three")
        .unwrap_err()
        .to_string();
    assert!(e.contains("link: is a symbolic link"), "{e}");
    mkfifo(&d.join("fifo"));
    let e = grasp::io::write_atomic(&d.join("fifo"), b"three")
        .unwrap_err()
        .to_string();
    assert!(e.contains("fifo: is a FIFO"), "{e}");
    assert_eq!(std::fs::read_to_string(d.join("a/b.txt")).unwrap(), "two");
    assert_eq!(listing(&d), ["a", "fifo", "link"]);
    assert_eq!(listing(&d.join("a")), ["b.txt"]);
}

#[test]
fn names_a_run_prints_have_their_non_printing_characters_escaped() {
    // An object named with a terminal escape and a bidi override: the run's
    // table and `explain` show them as \u{..}, never raw.
    let dir = fresh_dir("printed-names");
    let text = std::fs::read_to_string(scene_path("lift_steel_cylinder.ron"))
        .unwrap()
        .replace("\"steel_cylinder\"", "\"bar\\u{1b}[31m\\u{202e}\"");
    let scene = dir.join("named.ron");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    for args in [vec!["run", s(&scene), "-o", s(&out)], vec!["explain", s(&scene)]] {
        let (code, stdout, stderr) = grasp(&args);
        assert_eq!(code, 0, "{args:?}: {stderr}");
        assert!(
            !stdout.contains('\u{1b}') && !stdout.contains('\u{202e}'),
            "{args:?}: {stdout}"
        );
        assert!(stdout.contains("bar\\u{1b}[31m\\u{202e}"), "{args:?}: {stdout}");
    }
}

//! `mecanum animate`: trace CSVs of a run become a looping GIF with one
//! frame per `speed / fps` seconds that shows the robot moving; bad input is
//! refused with the problem named (exit 2) and nothing written.

use std::path::Path;

mod common;
use common::{assert_refused, mecanum, short, temp_dir};

/// The frames of a GIF, each as its RGBA pixels.
fn frames(path: &Path) -> (u16, u16, Vec<Vec<u8>>) {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options
        .read_info(std::fs::File::open(path).unwrap())
        .unwrap();
    let (w, h) = (decoder.width(), decoder.height());
    let mut out = Vec::new();
    while let Some(frame) = decoder.read_next_frame().unwrap() {
        assert_eq!((frame.width, frame.height), (w, h), "every frame is whole");
        out.push(frame.buffer.to_vec());
    }
    (w, h, out)
}

#[test]
fn traces_become_a_gif_of_the_robot_moving() {
    let dir = temp_dir("animate");
    std::fs::write(dir.join("a.toml"), short()).unwrap();
    let o = mecanum(
        &[
            "compare",
            "a.toml",
            "--controllers",
            "fxafc-g,stsmc",
            "--out",
            "c",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mecanum(
        &[
            "animate",
            "c/nominal-fxafc-g.csv",
            "c/nominal-stsmc.csv",
            "--out",
            "gif/robot.gif",
            "--fps",
            "10",
            "--speed",
            "0.5",
            "--width",
            "400",
            "--height",
            "300",
        ],
        &dir,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (w, h, frames) = frames(&dir.join("gif/robot.gif"));
    assert_eq!((w, h), (400, 300));
    // 1 s at half speed and 10 frames per second: t = 0, 0.05, ..., 1.
    assert_eq!(frames.len(), 21);
    assert_ne!(frames[0], frames[20], "the robot moves");
    assert!(
        std::fs::read_dir(dir.join("gif")).unwrap().count() == 1,
        "no temporary file left"
    );

    // Again without --force: refused, the file kept.
    let before = std::fs::read(dir.join("gif/robot.gif")).unwrap();
    let o = mecanum(
        &["animate", "c/nominal-stsmc.csv", "--out", "gif/robot.gif"],
        &dir,
    );
    assert_refused(&o, &["gif/robot.gif exists", "--force"]);
    assert_eq!(std::fs::read(dir.join("gif/robot.gif")).unwrap(), before);
}

#[test]
fn bad_input_is_refused_with_the_problem_named() {
    let dir = temp_dir("animate-bad");
    std::fs::write(dir.join("log.csv"), "t,x\n0,1\n").unwrap();
    std::fs::write(dir.join("bad.csv"), "t,x,y,theta,x_ref,y_ref,theta_ref,tau1,tau2,tau3,tau4\n0,0,0,0,0,0,0,0,0,0,0\n0.1,0,zero,0,0,0,0,0,0,0,0\n").unwrap();
    let cases: [(&[&str], &[&str]); 6] = [
        (
            &["animate", "log.csv", "--out", "a.gif"],
            &["log.csv", "no column y, theta"],
        ),
        (
            &["animate", "bad.csv", "--out", "a.gif"],
            &["bad.csv", "column y", "\"zero\" is not a number"],
        ),
        (
            &["animate", "missing.csv", "--out", "a.gif"],
            &["missing.csv", "cannot read"],
        ),
        (
            &["animate", "log.csv", "--out", "a.mp4"],
            &["a.mp4", "name a .gif file"],
        ),
        (
            &["animate", "log.csv", "--out", "a.gif", "--fps", "0"],
            &["--fps 0"],
        ),
        (
            &["animate", "log.csv", "--out", "a.gif", "--width", "20"],
            &["--width 20"],
        ),
    ];
    for (args, words) in cases {
        let o = mecanum(args, &dir);
        assert_refused(&o, words);
        assert!(
            !dir.join("a.gif").exists() && !dir.join("a.mp4").exists(),
            "{args:?} wrote a file"
        );
    }
    // An output that is an input.
    std::fs::write(dir.join("x.gif"), "GIF").unwrap();
    let o = mecanum(&["animate", "x.gif", "--out", "x.gif", "--force"], &dir);
    assert_refused(&o, &["x.gif", "is an input of this command"]);
}

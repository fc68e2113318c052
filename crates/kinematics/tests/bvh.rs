//! Invariants of the BVH importer: the parser follows the file's channel order and names line and
//! token on bad input; a humanoid3d clip written as BVH and imported again is itself; the CMU walks
//! retarget to a walk (alternating feet on the ground, a human walking speed, knees bending
//! forward) with a stated reconstruction error.
use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DQuat, DVec3};
use kinematics::bvh::{Bvh, JointMap, RetargetOptions, humanoid3d_to_bvh, retarget};
use kinematics::math::angle_between;
use kinematics::{Clip, ClipFile, ClipOptions, LoopMode, Pose, WorldPose, check_clip, humanoid3d};

fn mocap(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/mocap")
        .join(name)
}

fn motion(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../motions")
        .join(format!("humanoid3d_{name}.txt"))
}

const HAND_MADE: &str = "HIERARCHY
ROOT pelvis
{
  OFFSET 5 6 7
  CHANNELS 6 Yrotation Xposition Zrotation Yposition Zposition Xrotation
  JOINT arm
  {
    OFFSET 1 2 3
    CHANNELS 4 Xrotation Zrotation Yrotation Yposition
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0 0
30 1 45 2 3 60 10 20 90 7
";

/// Channels are applied in the order the file lists them, in degrees; position channels replace
/// the offset's coordinate (the root's offset 5 6 7 is not added; the arm keeps its offset's x and
/// z). Negative control: composing the same angles in another order gives another pose.
#[test]
fn a_hand_made_bvh_with_a_known_rotation_order_gives_the_known_pose() {
    let bvh = Bvh::parse(HAND_MADE, Path::new("hand.bvh")).unwrap();
    assert_eq!(bvh.num_channels, 10);
    // The rest pose is the offsets: position channels at their offset's coordinate.
    assert_eq!(bvh.rest_values(), [0.0, 5.0, 0.0, 6.0, 7.0, 0.0, 0.0, 0.0, 0.0, 2.0]);
    assert_eq!(bvh.joints[1].end_site, Some(DVec3::new(0.0, -1.0, 0.0)));
    let (mut rot, mut pos) = (Vec::new(), Vec::new());
    bvh.world_transforms(&bvh.frames[1], &mut rot, &mut pos);
    let d = f64::to_radians;
    let root = DQuat::from_rotation_y(d(30.0)) * DQuat::from_rotation_z(d(45.0)) * DQuat::from_rotation_x(d(60.0));
    let arm_local = DQuat::from_rotation_x(d(10.0)) * DQuat::from_rotation_z(d(20.0)) * DQuat::from_rotation_y(d(90.0));
    assert!(rot[0].angle_between(root) < 1e-9);
    assert!(rot[1].angle_between(root * arm_local) < 1e-9);
    assert!((pos[0] - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-12);
    assert!((pos[1] - (DVec3::new(1.0, 2.0, 3.0) + root * DVec3::new(1.0, 7.0, 3.0))).length() < 1e-9);
    // By hand: Ry(30)·Rz(45)·Rx(60) takes the x axis to (cos45·cos30, sin45, −cos45·sin30).
    let x = rot[0] * DVec3::X;
    let c45 = d(45.0).cos();
    assert!((x - DVec3::new(c45 * d(30.0).cos(), d(45.0).sin(), -c45 * d(30.0).sin())).length() < 1e-9);
    let other = DQuat::from_rotation_x(d(60.0)) * DQuat::from_rotation_z(d(45.0)) * DQuat::from_rotation_y(d(30.0));
    assert!(
        rot[0].angle_between(other) > 0.1,
        "the order must matter for this test to mean anything"
    );
}

fn parse_err(text: &str) -> String {
    match Bvh::parse(text, Path::new("bad.bvh")) {
        Ok(_) => panic!("parsed:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_files_get_errors_naming_the_line_and_the_token() {
    let m = "a finite number of magnitude at most 1e7";
    let cases: [(String, String); 11] = [
        (
            HAND_MADE.replace("HIERARCHY", "HIERARCHIE"),
            "bad.bvh: line 1: expected \"HIERARCHY\", found \"HIERARCHIE\"".into(),
        ),
        (
            HAND_MADE.replace("OFFSET 1 2 3", "OFFSET 1 two 3"),
            format!("line 8: expected the joint's offset y ({m}), found \"two\""),
        ),
        (
            HAND_MADE.replace("OFFSET 1 2 3", "OFFSET 1 2e300 3"),
            format!("line 8: expected the joint's offset y ({m}), found \"2e300\""),
        ),
        (
            HAND_MADE.replace("Xrotation Zrotation Yrotation", "Xrotation Wrotation Yrotation"),
            "line 9: expected a channel (Xposition".into(),
        ),
        (
            HAND_MADE.replace("Xrotation Zrotation Yrotation", "Xrotation Xrotation Yrotation"),
            "line 9: joint \"arm\" lists the channel Xrotation twice".into(),
        ),
        (
            HAND_MADE.replace("CHANNELS 4", "CHANNELS 7"),
            "line 9: expected a channel count from 0 to 6, found 7".into(),
        ),
        (
            HAND_MADE.replace("JOINT arm", "JOINT"),
            "line 6: expected a joint name after ROOT or JOINT, on the same line, found \"{\" on the next line".into(),
        ),
        (
            HAND_MADE.replace("30 1 45 2 3 60 10 20 90 7", "30 1 45 2 3 60 10 20 90"),
            "line 20: frame 1 has 9 values, expected 10".into(),
        ),
        (
            HAND_MADE.replace("30 1 45 2 3 60 10 20 90 7", "30 1 45 2 3 nan 10 20 90 7"),
            "line 20: expected frame 1: a finite channel value of magnitude at most 1e7, found \"nan\"".into(),
        ),
        (
            HAND_MADE.replace("Frames: 2", "Frames: 3"),
            "line 17: Frames: 3 declared, but 2 frame lines follow".into(),
        ),
        (
            HAND_MADE.replace("Frame Time: 0.5", "Frame Time: 0"),
            "line 18: Frame Time: expected seconds per frame in (1e-6, 1], found 0".into(),
        ),
    ];
    for (text, expected) in cases {
        let e = parse_err(&text);
        assert!(e.contains(&expected), "{e:?} does not contain {expected:?}");
    }
    let cut = HAND_MADE.find("OFFSET 1 2 3").unwrap() + "OFFSET 1 2".len();
    let e = parse_err(&HAND_MADE[..cut]);
    assert!(
        e.contains(&format!(
            "line 8: expected the joint's offset z ({m}), found the end of the file"
        )),
        "{e}"
    );
    let dup = HAND_MADE.replace("JOINT arm", "JOINT pelvis");
    assert!(parse_err(&dup).contains("line 6: a second joint named \"pelvis\""));
    // A byte-order mark is skipped; nesting deeper than MAX_DEPTH is refused before recursing.
    assert!(Bvh::parse(&format!("\u{feff}{HAND_MADE}"), Path::new("bom.bvh")).is_ok());
    let mut deep = String::from("HIERARCHY\nROOT j0\n{\nOFFSET 0 0 0\nCHANNELS 0\n");
    for i in 1..80 {
        deep += &format!("JOINT j{i}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n");
    }
    deep += &"}\n".repeat(80);
    deep += "MOTION\nFrames: 1\nFrame Time: 0.1\n\n";
    let e = parse_err(&deep);
    assert!(e.contains("joints nested more than 64 deep"), "{e}");
}

/// The shipped walk, written as BVH by `humanoid3d_to_bvh` and imported with the defaults, is the
/// walk again: every rotation within 1e-5 rad, the root within 0.1 mm (after the importer's ground
/// shift), the knees' signs kept. So is the same walk in a Z-up world (every offset and rotation
/// turned 90° about x), and the same walk with a T-pose rest (the arms' offsets swung out to the
/// sides and their rotations compensated): the axis conversion and the rest-pose alignment undo
/// them exactly. Negative control: the file with its channel order declared wrongly is not the walk.
#[test]
fn a_humanoid3d_clip_written_as_bvh_and_imported_again_is_itself() {
    let skeleton = humanoid3d();
    let file = ClipFile::read(&motion("walk"), &skeleton).unwrap();
    let mut poses = Vec::new();
    for frame in &file.frames {
        let mut p = Pose::identity(skeleton.joints.len());
        p.read_deepmimic(&skeleton, &frame[1..]);
        poses.push(p);
    }
    let dt = file.frames[0][0];
    let text = humanoid3d_to_bvh(&poses, dt, &skeleton);
    let import = |text: &str| {
        let bvh = Bvh::parse(text, Path::new("walk.bvh")).unwrap();
        let map = JointMap::detect(&bvh).unwrap();
        let options = RetargetOptions {
            rate_hz: 1.0 / dt,
            loop_mode: LoopMode::Wrap,
            ..RetargetOptions::default()
        };
        retarget(&bvh, &map, &skeleton, &options).unwrap()
    };
    let back = import(&text);
    assert_eq!(back.poses.len(), poses.len());
    assert!((back.report.scale_m_per_unit - 1.0).abs() < 1e-6);
    let worst = |got: &[Pose]| {
        let mut rot = 0.0_f32;
        let mut root = 0.0_f32;
        for (a, b) in got.iter().zip(&poses) {
            rot = rot.max(angle_between(a.root_rot_world, b.root_rot_world));
            for j in 0..skeleton.joints.len() {
                rot = rot.max(angle_between(a.joint_rot_local[j], b.joint_rot_local[j]));
            }
            let mut d = a.root_pos_world_m - b.root_pos_world_m;
            d.y -= back.report.ground_shift_m as f32;
            root = root.max(d.length());
        }
        (rot, root)
    };
    let (rot, root) = worst(&back.poses);
    eprintln!(
        "round trip: worst rotation {rot:.2e} rad, root {root:.2e} m, ground shift {:.4} m",
        back.report.ground_shift_m
    );
    assert!(rot < 1e-5 && root < 1e-4, "rotation {rot}, root {root}");
    assert!(
        back.report.ground_shift_m.abs() < 0.02,
        "the shipped walk already stands on the ground"
    );
    // The same motion, rebuilt in a Z-up world and with a T-pose rest.
    let original = Bvh::parse(&text, Path::new("walk.bvh")).unwrap();
    for (what, variant) in [("Z-up", z_up(&original)), ("T-pose rest", t_pose_rest(&original))] {
        let moved = variant
            .joints
            .iter()
            .zip(&original.joints)
            .any(|(a, b)| (a.offset - b.offset).length() > 0.05);
        assert!(
            moved,
            "{what}: the variant's offsets must differ for this test to mean anything"
        );
        let map = JointMap::detect(&variant).unwrap();
        let options = RetargetOptions {
            rate_hz: 1.0 / dt,
            loop_mode: LoopMode::Wrap,
            ..RetargetOptions::default()
        };
        let got = retarget(&variant, &map, &skeleton, &options).unwrap();
        let (rot, root) = worst(&got.poses);
        eprintln!("{what}: worst rotation {rot:.2e} rad, root {root:.2e} m");
        assert!(rot < 1e-5 && root < 1e-4, "{what}: rotation {rot}, root {root}");
    }
    // Negative control: the same numbers declared as XYZ instead of ZYX.
    let wrong = text.replace("Zrotation Yrotation Xrotation", "Xrotation Yrotation Zrotation");
    let (rot, _) = worst(&import(&wrong).poses);
    assert!(rot > 0.05, "a wrong channel order went unnoticed ({rot} rad)");
}

/// `bvh` with every joint's offset (and End Site) mapped by `offset(joint, v)`, every local
/// rotation by `rot(joint, L)` and the root's translation by `root_pos`, written back into the same
/// channels (ZYX rotations).
fn rebuild(
    bvh: &Bvh,
    rot: impl Fn(&str, DQuat) -> DQuat,
    offset: impl Fn(&str, bool, DVec3) -> DVec3,
    root_pos: impl Fn(DVec3) -> DVec3,
) -> Bvh {
    use glam::EulerRot;
    use kinematics::bvh::Channel;
    let mut out = bvh.clone();
    for joint in &mut out.joints {
        joint.offset = offset(&joint.name, false, joint.offset);
        joint.end_site = joint.end_site.map(|e| offset(&joint.name, true, e));
    }
    for (f, frame) in out.frames.iter_mut().enumerate() {
        for (j, joint) in bvh.joints.iter().enumerate() {
            let (l, t) = bvh.local_transform(j, &bvh.frames[f]);
            let (z, y, x) = rot(&joint.name, l).to_euler(EulerRot::ZYX);
            let p = root_pos(t);
            for (k, c) in joint.channels.iter().enumerate() {
                frame[joint.first_channel + k] = match c {
                    Channel::Zrotation => z.to_degrees(),
                    Channel::Yrotation => y.to_degrees(),
                    Channel::Xrotation => x.to_degrees(),
                    Channel::Xposition => p.x,
                    Channel::Yposition => p.y,
                    Channel::Zposition => p.z,
                };
            }
        }
    }
    out
}

/// The motion in a Z-up world: every offset and position turned by `R` = 90° about x, every local
/// rotation conjugated (`R·L·R⁻¹`).
fn z_up(bvh: &Bvh) -> Bvh {
    let r = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_2);
    rebuild(bvh, |_, l| r * l * r.conjugate(), |_, _, o| r * o, |p| r * p)
}

/// The motion with a T-pose rest: below each shoulder the offsets are swung by `S` (the arm out to
/// its side), the shoulder's rotation becomes `L·S⁻¹` and the elbow's `S·L·S⁻¹`, so that every joint
/// stays where it was in every frame.
fn t_pose_rest(bvh: &Bvh) -> Bvh {
    let s = |name: &str| {
        let side = if name.starts_with("Right") { 1.0 } else { -1.0 };
        DQuat::from_rotation_arc(DVec3::NEG_Y, DVec3::Z * side)
    };
    rebuild(
        bvh,
        |name, l| match name {
            "RightArm" | "LeftArm" => l * s(name).conjugate(),
            "RightForeArm" | "LeftForeArm" => s(name) * l * s(name).conjugate(),
            _ => l,
        },
        |name, end_site, o| match (name, end_site) {
            ("RightForeArm" | "LeftForeArm" | "RightHand" | "LeftHand", _) => s(name) * o,
            _ => o,
        },
        |p| p,
    )
}

struct Walk {
    poses: Vec<Pose>,
    rate_hz: f64,
}

fn import_cmu(name: &str) -> (Walk, kinematics::bvh::RetargetReport) {
    let skeleton = humanoid3d();
    let bvh = Bvh::read(&mocap(name)).unwrap();
    let map = JointMap::detect(&bvh).unwrap();
    assert_eq!(map.source("chest").map(|s| bvh.joints[s].name.as_str()), Some("Spine1"));
    let options = RetargetOptions {
        rest_frame: Some(0),
        first_frame: 1,
        ..RetargetOptions::default()
    };
    let r = retarget(&bvh, &map, &skeleton, &options).unwrap();
    // The written clip reads back and passes the checker without penetrating the ground.
    let text = r.clip.to_text();
    let file = ClipFile::parse(&text, Path::new("cmu.txt"), &skeleton).unwrap();
    let check = check_clip(&file, &skeleton);
    assert!(
        check.lowest_point_m.0 > -1e-3 && check.frames_below_ground == 0,
        "{name}: penetrates the ground: {}",
        check.to_text()
    );
    let _ = Clip::from_file(&file, &skeleton, ClipOptions::default());
    (
        Walk {
            poses: r.poses,
            rate_hz: 30.0,
        },
        r.report,
    )
}

/// Both CMU walks: the feet take turns being the lower one (1.4 to 3 times a second), each
/// foot comes down to within 3 cm of the ground in every second, the root moves forward at a
/// human walking speed (0.7–1.8 m/s), the knees bend only forward (at most 1° of hyperextension)
/// and by at least 50°; the mapped joints lie within 30 mm (mean) and 150 mm (max) of the source
/// rebuilt with humanoid3d's bone lengths.
#[test]
fn the_cmu_walks_retarget_to_a_walk() {
    let skeleton = humanoid3d();
    for name in ["cmu_12_01_walk.bvh", "cmu_02_01_walk.bvh"] {
        let (walk, report) = import_cmu(name);
        let mut world = WorldPose::new(&skeleton);
        let foot = |w: &WorldPose, j: usize| {
            let b = &skeleton.bodies[j];
            w.body_pos_world_m[j].y - b.shape.support_below(w.joint_rot_world[j])
        };
        let (mut right, mut left) = (Vec::new(), Vec::new());
        for p in &walk.poses {
            world.update_positions(p);
            right.push(foot(&world, 5));
            left.push(foot(&world, 11));
        }
        // Alternation: which foot is lower, with 1 cm of hysteresis.
        let mut lower = 0i32;
        let mut switches = 0u32;
        for (r, l) in right.iter().zip(&left) {
            let now = if r + 0.01 < *l {
                1
            } else if l + 0.01 < *r {
                -1
            } else {
                lower
            };
            if now != 0 && lower != 0 && now != lower {
                switches += 1;
            }
            lower = now;
        }
        let per_second = walk.rate_hz as usize;
        let strikes = |h: &[f32]| {
            h.chunks(per_second)
                .filter(|c| c.len() == per_second)
                .all(|c| c.iter().copied().fold(f32::INFINITY, f32::min) < 0.03)
        };
        let first = walk.poses[0].root_pos_world_m;
        let last = walk.poses.last().unwrap().root_pos_world_m;
        let duration = (walk.poses.len() - 1) as f64 / walk.rate_hz;
        let speed = f64::from(glam::Vec2::new(last.x - first.x, last.z - first.z).length()) / duration;
        let (_, knee_lo, knee_hi) = report.hinge_range_deg[0].clone();
        let (_, knee2_lo, knee2_hi) = report.hinge_range_deg[2].clone();
        eprintln!(
            "{name}: {switches} foot alternations, speed {speed:.2} m/s, knees {knee_lo:.0}..{knee_hi:.1}° and {knee2_lo:.0}..{knee2_hi:.1}°, \
             position error mean {:.1} mm max {:.1} mm, median lowest point {:.1} mm, floor slope {:.2} cm/m",
            report.position_error_m.0 * 1e3,
            report.position_error_m.1 * 1e3,
            report.median_lowest_point_m * 1e3,
            report.floor_slope * 100.0
        );
        let cadence = f64::from(switches) / duration;
        assert!(
            (1.4..3.0).contains(&cadence),
            "{name}: the feet alternated {switches} times in {duration} s"
        );
        assert!(
            strikes(&right) && strikes(&left),
            "{name}: a foot stayed off the ground for a second"
        );
        assert!((0.7..1.8).contains(&speed), "{name}: walking speed {speed} m/s");
        for (lo, hi) in [(knee_lo, knee_hi), (knee2_lo, knee2_hi)] {
            assert!(hi < 1.0 && lo < -50.0, "{name}: knee range {lo}..{hi}°");
        }
        assert!(
            report.position_error_m.0 < 0.03 && report.position_error_m.1 < 0.15,
            "{name}: {:?}",
            report.position_error_m
        );
        assert!(
            report.median_lowest_point_m < 0.05,
            "{name}: feet float {} m",
            report.median_lowest_point_m
        );
        assert!(
            report.hinge_dropped_deg[0].1 < 1.0 && report.hinge_dropped_deg[2].1 < 1.0,
            "CMU knees are hinges"
        );
    }
}

/// A skeleton no family fits is an error listing its joints; a TOML map with renamed joints gives
/// the same clip as the built-in family; a map naming a missing joint is an error naming it.
#[test]
fn joint_maps_from_files_and_their_errors() {
    let skeleton = humanoid3d();
    let file = ClipFile::read(&motion("walk"), &skeleton).unwrap();
    let mut poses = Vec::new();
    for frame in &file.frames {
        let mut p = Pose::identity(skeleton.joints.len());
        p.read_deepmimic(&skeleton, &frame[1..]);
        poses.push(p);
    }
    let text = humanoid3d_to_bvh(&poses, 1.0 / 30.0, &skeleton);
    let renames = [
        ("Hips", "pelvis"),
        ("Spine1", "spine_03"),
        ("Head", "head"),
        ("RightUpLeg", "thigh_r"),
        ("RightLeg", "calf_r"),
        ("RightFoot", "foot_r"),
        ("RightArm", "upperarm_r"),
        ("RightForeArm", "lowerarm_r"),
        ("RightHand", "hand_r"),
        ("LeftUpLeg", "thigh_l"),
        ("LeftLeg", "calf_l"),
        ("LeftFoot", "foot_l"),
        ("LeftArm", "upperarm_l"),
        ("LeftForeArm", "lowerarm_l"),
        ("LeftHand", "hand_l"),
    ];
    let mut renamed = text.clone();
    for (a, b) in renames {
        renamed = renamed.replace(&format!("JOINT {a}\n"), &format!("JOINT {b}\n"));
        renamed = renamed.replace(&format!("ROOT {a}\n"), &format!("ROOT {b}\n"));
    }
    let bvh = Bvh::parse(&renamed, Path::new("ue.bvh")).unwrap();
    let e = JointMap::detect(&bvh).unwrap_err().to_string();
    assert!(
        e.contains("ue.bvh: no built-in joint-name family") && e.contains("thigh_r") && e.contains("--map"),
        "{e}"
    );
    let targets = JointMap::TARGETS;
    let map_text: String = targets
        .iter()
        .zip(renames)
        .map(|(t, (_, b))| format!("{t} = \"{b}\"\n"))
        .collect();
    let map = JointMap::from_toml(&map_text, "ue.toml", &bvh).unwrap();
    let o = RetargetOptions::default();
    let a = retarget(&bvh, &map, &skeleton, &o).unwrap();
    let original = Bvh::parse(&text, Path::new("walk.bvh")).unwrap();
    let b = retarget(&original, &JointMap::detect(&original).unwrap(), &skeleton, &o).unwrap();
    assert_eq!(a.clip.frames, b.clip.frames);
    let bad = map_text.replace("\"calf_r\"", "\"shin_r\"");
    let e = JointMap::from_toml(&bad, "ue.toml", &bvh).unwrap_err().to_string();
    assert!(e.contains("ue.toml: right_knee = \"shin_r\": no such joint"), "{e}");
    let doubled = map_text.replace("right_knee = \"calf_r\"", "right_knee = \"calf_l\"");
    let e = JointMap::from_toml(&doubled, "ue.toml", &bvh).unwrap_err().to_string();
    assert!(e.contains("both mapped to \"calf_l\""), "{e}");
    let crossed = map_text
        .replace("right_knee = \"calf_r\"", "right_knee = \"X\"")
        .replace("left_knee = \"calf_l\"", "left_knee = \"calf_r\"")
        .replace("right_knee = \"X\"", "right_knee = \"calf_l\"");
    let e = JointMap::from_toml(&crossed, "ue.toml", &bvh).unwrap_err().to_string();
    assert!(
        e.contains("right_knee is mapped to \"calf_l\", which is not below right_hip's joint \"thigh_r\""),
        "{e}"
    );
    let missing = map_text.replace("neck = \"head\"\n", "");
    let e = JointMap::from_toml(&missing, "ue.toml", &bvh).unwrap_err().to_string();
    assert!(e.contains("ue.toml: missing targets: neck"), "{e}");
}

/// `kinematics import-bvh` writes a clip that `kinematics check` accepts and prints both reports.
#[test]
fn import_bvh_writes_a_checked_clip() {
    let out = std::env::temp_dir().join(format!("mimic-import-{}.txt", std::process::id()));
    let run = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .args([
            "import-bvh",
            mocap("cmu_12_01_walk.bvh").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .args(["--rest-frame", "0", "--skip", "1"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{text}{}", String::from_utf8_lossy(&run.stderr));
    for needle in [
        "joint map: CMU / SFU",
        "chest           ← Spine1",
        "131 frames at 30.0 Hz",
        "lowest body point",
        "right_knee",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in\n{text}");
    }
    let check = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .arg("check")
        .arg(&out)
        .output()
        .unwrap();
    assert!(check.status.success());
    let missing = Command::new(env!("CARGO_BIN_EXE_kinematics"))
        .args(["import-bvh", "no-such.bvh", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no-such.bvh"));
    let _ = std::fs::remove_file(out);
}

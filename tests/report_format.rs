//! The report's typed values are written with the spellings reports have
//! always had (strings in RON too, "" where there is none) and read back to
//! the same values from JSON and RON.

mod common;
use common::{FailureKind, Outcome, hand, load, load_text, run, scene_path};
use grasp::geometry::PairId;
use grasp::io::Report;
use grasp::knowledge::{FacePreference, GraspKind, Level, Opposition, ThumbPosture, VfMember};
use grasp::model::Digit;
use grasp::motion::StopCause;

#[test]
fn report_values_keep_their_spellings_and_read_back() {
    let (_, report) = run(&load("two_hands.ron"));
    let right = hand(&report, "right");
    assert_eq!(right.outcome, Outcome::Grasped);
    assert_eq!(right.opposition, Some(Opposition::Palm));
    assert_eq!(right.vf1, [VfMember::Palm]);
    assert_eq!(right.vf3, [VfMember::Digit(Digit::Thumb)]);
    assert_eq!(
        hand(&report, "overreach").outcome,
        Outcome::Failed(FailureKind::Unreachable)
    );
    let ron = report.to_ron();
    for written in [
        "outcome: \"grasped\"",
        "outcome: \"unreachable\"",
        "force: \"High\"",
        "opposition: \"palm\"",
        "grasp: \"power_thumb_abducted\"",
        "thumb: \"abducted\"",
        "vf1: [\n                \"palm\",",
        "face_preference: \"side\"",
        "digit: \"thumb\"",
        "stopped_by: Some(\"object\")",
    ] {
        assert!(ron.contains(written), "{written} not in\n{ron}");
    }
    let pair = right.opposition_pair.expect("a planned hand has a pair");
    assert!(ron.contains(&format!("opposition_pair: \"{pair}\"")));
    assert!(matches!(pair, PairId::RadialFacing | PairId::RadialAcross), "{pair:?}");
    let back: Report = serde_json::from_str(&report.to_json()).expect("the JSON report reads back");
    assert_eq!(back, report);
    let back: Report = ron::from_str(&ron).expect("the RON report reads back");
    assert_eq!(back, report);
}

/// A hand no rule covers has no opposition, grasp, thumb, pair or face
/// preference: each is written "" and read back as none.
#[test]
fn values_a_failed_hand_lacks_are_empty_strings() {
    let text = std::fs::read_to_string(scene_path("lift_heavy_box.ron")).unwrap();
    let text = text
        .replace("Cuboid(size_m: (0.05, 0.16, 0.05))", "Cuboid(size_m: (0.5, 0.5, 0.5))")
        .replace("position_m: (0.42, 0.08, 0.02)", "position_m: (0.8, 0.25, 0.02)")
        .replace(
            "task: Goal(\"lift_heavy_box\")",
            "task: Attributes((force: High, precision: High))",
        );
    let (_, report) = run(&load_text(&text));
    let h = hand(&report, "right");
    assert_eq!(h.outcome, Outcome::Failed(FailureKind::NoRule));
    assert_eq!((h.force, h.precision), (Some(Level::High), Some(Level::High)));
    assert_eq!((h.opposition, h.grasp, h.thumb), (None, None, None));
    assert_eq!((h.opposition_pair, h.face_preference), (None, None));
    let ron = report.to_ron();
    for empty in ["opposition", "grasp", "thumb", "opposition_pair", "face_preference"] {
        assert!(ron.contains(&format!("{empty}: \"\",")), "{empty} not empty in\n{ron}");
    }
    let back: Report = serde_json::from_str(&report.to_json()).unwrap();
    assert_eq!(back, report);
}

/// The file spellings of the knowledge terms (`Palm`, `PowerThumbAbducted`)
/// and the report spellings (`palm`, `power_thumb_abducted`) both read.
#[test]
fn knowledge_terms_read_in_file_and_report_spelling() {
    for (text, want) in [
        ("Palm", Opposition::Palm),
        ("palm", Opposition::Palm),
        ("Side", Opposition::Side),
    ] {
        assert_eq!(ron::from_str::<Opposition>(text).unwrap(), want, "{text}");
    }
    assert_eq!(
        ron::from_str::<GraspKind>("power_thumb_adducted").unwrap(),
        GraspKind::PowerThumbAdducted
    );
    assert_eq!(
        ron::from_str::<ThumbPosture>("Adducted").unwrap(),
        ThumbPosture::Adducted
    );
    assert_eq!(ron::from_str::<FacePreference>("top").unwrap(), FacePreference::Top);
    assert_eq!(GraspKind::LateralPinch.to_string(), "lateral_pinch");
    assert_eq!(StopCause::Nothing.to_string(), "nothing");
    assert_eq!(Outcome::Failed(FailureKind::TooWide).to_string(), "too_wide");
    assert_eq!(VfMember::DigitSide(Digit::Index).to_string(), "index_side");
    assert_eq!(
        serde_json::from_str::<VfMember>("\"index_side\"").unwrap(),
        VfMember::DigitSide(Digit::Index)
    );
    assert!(serde_json::from_str::<VfMember>("\"elbow\"").is_err());
}

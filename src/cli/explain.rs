//! `grasp explain`: what the rules know of each hand's object and task,
//! what they assumed, why each rule ranked before the fired one did not
//! fire, the decision and the goal's expected grasp.

use crate::error::Printable;
use crate::geometry::shapes::opposable_pairs;
use crate::io::scene::Scene;
use crate::knowledge::ObjectFacts;
use crate::model::hand::{build_skeleton, start_pose};
use crate::model::skeleton::Digit;

/// An object's name and what the rules know of it.
fn object_facts(name: &str, facts: &ObjectFacts) -> String {
    let flat = if facts.lies_flat {
        ", lying flat on the table"
    } else {
        ""
    };
    format!(
        "{} ({:?} {:.4} x {:.4} x {:.4} m, mass {}, material {}{flat})",
        Printable(name),
        facts.shape,
        facts.thickness_m,
        facts.width_m,
        facts.length_m,
        facts.mass_kg.map_or("not given".into(), |m| format!("{m} kg")),
        Printable(facts.material.as_deref().unwrap_or("not given")),
    )
}

/// The rule engine's account of every hand of a scene, as text.
pub fn explain(scene: &Scene) -> String {
    let mut out = String::new();
    for h in &scene.hands {
        let o = &scene.objects[h.object];
        let model = build_skeleton(&h.hand, &h.arm, h.side);
        let facts: &ObjectFacts = &o.facts;
        out += &format!("hand {} -> object {}\n", h.name, object_facts(&o.name, facts));
        // The pairs the opposition search sees: the object where it stands,
        // a cylinder's round side facing the hand's start.
        let start = start_pose(&model, h.start_xz, h.start_yaw);
        let pairs: Vec<String> = opposable_pairs(&o.shape, &o.pose, start.translation)
            .iter()
            .map(|p| format!("{} {:.4} m", p.id, p.width))
            .collect();
        out += &format!("  opposable surface pairs: {}\n", pairs.join(", "));
        out += &format!(
            "  task: {} (force {}, precision {}); palm width {:.4} m\n",
            h.goal.as_deref().unwrap_or("attributes"),
            h.task.force.map_or("?".into(), |l| format!("{l:?}")),
            h.task.precision.map_or("?".into(), |l| format!("{l:?}")),
            model.palm_width()
        );
        match scene.knowledge.infer(facts, &h.task, model.palm_width()) {
            Ok(inf) => {
                for a in &inf.assumptions {
                    out += &format!("  assumed: {a}\n");
                }
                for t in &inf.trace {
                    out += &format!("  did not fire: {t}\n");
                }
                let vf2: Vec<String> = inf.vf2.iter().map(Digit::to_string).collect();
                out += &format!(
                    "  fired: {} -> {} opposition, {}, thumb {}, VF2 [{}], posture {}\n",
                    inf.rule,
                    inf.decision.opposition,
                    inf.decision.grasp,
                    inf.decision.grasp.thumb(),
                    vf2.join(", "),
                    inf.posture
                );
                if let Some(r) = scene.knowledge.rules.iter().find(|r| r.name == inf.rule) {
                    out += &format!("  source: {}\n", r.source);
                }
                if let Some(g) = h.goal.as_deref().and_then(|g| scene.knowledge.task(g)) {
                    let e = &g.expected;
                    let vf2: Vec<String> = e.vf2.iter().map(Digit::to_string).collect();
                    out += &format!(
                        "  expected: {} opposition, thumb {}, VF2 [{}], posture {} ({})\n",
                        e.opposition,
                        e.thumb,
                        vf2.join(", "),
                        e.posture,
                        g.source
                    );
                }
            }
            Err(e) => {
                for a in &e.assumptions {
                    out += &format!("  assumed: {a}\n");
                }
                for t in &e.trace {
                    out += &format!("  did not fire: {t}\n");
                }
                out += "  no rule fired\n";
            }
        }
    }
    out
}

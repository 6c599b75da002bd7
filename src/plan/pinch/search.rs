//! The phases of one pinch search: the candidate hand orientations of each
//! opposable pair, placing a candidate clear of the object and the table,
//! and closing it in a dry run while turning the hand onto the opposition
//! vector.

use super::clearance::{approach_is_clear, is_clear};
use super::geometry::ContactSite;
use super::geometry::{
    OppositionLine, Pinch, PinchFailure, PinchGeometry, PinchTable, hand_depth, pinch_alignment_deg,
};
use super::input::{
    ALIGN_ITERATIONS, ALIGNMENT_GOAL_DEG, APERTURE_MARGINS_M, FINE_LIFT_STEP_M, FINE_LIFTS, LIFT_STEP_M, LIFT_STEPS,
    NEAR_TABLE_CLEARANCE_M, PinchInput, ROLL_STEPS, TABLE_CLEARANCE_M, closing_mode, lift_overlap,
};
use super::table::{CLOSED_MARGIN_M, LEVEL_AXIS_Y, table_ups};
use crate::geometry::contact::height_above_table;
use crate::geometry::pose::{Pose, rotation_angle_between};
use crate::geometry::shapes::{OpposablePair, half_extent};
use crate::model::skeleton::Digit;
use crate::motion::wrap::{
    CONTACT_REPORT_M, DigitWrap, TARGET_GAP_M, WrapScene, close_until_stopped, dry_run_ticks, member_gap, on_the_object,
};
use crate::plan::setting::{RESTING_FACE_Y, ROTATION_COST_M_PER_RAD, Refusal, Tally};
use glam::{Quat, Vec3};

/// Unit directions along which a face of `pair` extends (a box's other two
/// axes, a cylinder's axis and the tangent of its round side), then the same
/// negated.
fn face_axes(pair: &OpposablePair) -> [Vec3; 4] {
    let [a, b] = pair.along;
    [a, b, -a, -b]
}

/// The rotation taking hand direction `u` to `a` and (the part of) hand `z`
/// perpendicular to `u` to the part of `b` perpendicular to `a`.
fn frame_rotation(u: Vec3, z: Vec3, a: Vec3, b: Vec3) -> Quat {
    let frame = |x: Vec3, y: Vec3| {
        let y = (y - x * y.dot(x)).normalize();
        glam::Mat3::from_cols(x, y, x.cross(y))
    };
    let h = frame(u.normalize(), z);
    let w = frame(a.normalize(), b);
    Quat::from_mat3(&(w * h.transpose())).normalize()
}
/// Widths this close count as the same (the thinnest pair of side opposition), metres.
const SAME_WIDTH_M: f32 = 1e-6;
/// The back of the hand never faces further down than this (its `y`): the
/// hand comes from the side or above, not from below.
const LOWEST_DORSAL_Y: f32 = -0.3;
/// A lift with at least this upward component (its `y`) is also tried just
/// clear of the table, in fine steps.
const LIFT_UP_Y: f32 = 0.1;
/// The closed pinch line is aligned well enough to stop turning the hand, degrees.
const ALIGNED_DEG: f32 = 0.2;
/// Fractions of the turn onto the opposition vector tried, the whole first.
const TURN_FRACTIONS: [f32; 2] = [1.0, 0.5];

/// A hand orientation for an opposable pair, before it is placed.
pub(super) struct Candidate {
    pub(super) pair: OpposablePair,
    pub(super) axis: Vec3,
    /// What its closed pinch line is measured against.
    pub(super) line: OppositionLine,
    pub(super) rotation: Quat,
    pub(super) s_contact: f32,
    pub(super) s_open: Vec<f32>,
    pub(super) centre: Vec3,
    pub(super) depth: f32,
    pub(super) preferred: bool,
    /// Direction the hand moves out from the object's centre to clear it.
    pub(super) lift: Vec3,
    pub(super) cost: f32,
}

/// What one pinch search works with, built once: its input, the pinch
/// geometry and the table of pinch lengths along the posture path.
pub(super) struct PinchSearch<'a> {
    pub(super) input: &'a PinchInput<'a>,
    pub(super) geom: PinchGeometry,
    pub(super) table: PinchTable,
    /// VF1's digit, then VF2's fingers.
    pub(super) contact_digits: Vec<Digit>,
}
impl<'a> PinchSearch<'a> {
    pub(super) fn new(input: &'a PinchInput<'a>) -> PinchSearch<'a> {
        let m = input.setting.model;
        let geom = PinchGeometry::new(m, input.vf1, input.vf2, input.site);
        let table = PinchTable::build(m, &geom, input.start_state, input.posture_state);
        let mut contact_digits = vec![input.vf1];
        contact_digits.extend_from_slice(input.vf2);
        PinchSearch {
            input,
            geom,
            table,
            contact_digits,
        }
    }

    /// The candidate orientations of every opposable pair the posture can
    /// pinch (side opposition: the thinnest pair only; not a pair with a
    /// face on the table), each pair noted in `tally` as it fits or not.
    pub(super) fn candidates(&self, tally: &mut Tally) -> Vec<Candidate> {
        let setting = &self.input.setting;
        let pairs = setting.pairs();
        let mut candidates = Vec::new();
        // Side opposition holds a flat object by its broad faces: the thinnest pair only.
        let thinnest = pairs.iter().map(|p| p.width).fold(f32::INFINITY, f32::min);
        for pair in pairs {
            if self.input.site == ContactSite::Side && pair.width > thinnest + SAME_WIDTH_M {
                continue;
            }
            if self.faces_the_table(&pair) {
                tally.note(format!("{}: one of its faces rests on the table", pair.id));
                continue;
            }
            self.pair_candidates(pair, tally, &mut candidates);
        }
        candidates
    }

    /// Whether one of `pair`'s faces is on the table (the object resting
    /// there): no pinch across it.
    fn faces_the_table(&self, pair: &OpposablePair) -> bool {
        self.input.setting.resting() && pair.axis.y.abs() > RESTING_FACE_Y
    }

    /// Where along the posture path the pinch matches `pair`'s width (plus
    /// the contact gaps), noting in `tally` a pair too wide or too narrow.
    fn contact_fraction(&self, pair: &OpposablePair, tally: &mut Tally) -> Option<f32> {
        let width = pair.width + 2.0 * TARGET_GAP_M;
        match self.table.find(self.input.setting.model, &self.geom, width) {
            Ok(s) => Some(s),
            Err(PinchFailure::TooWide { max, .. }) => {
                tally.too_wide = true;
                tally.note(format!(
                    "{}: width {:.4} m exceeds the posture's widest pinch {max:.4} m",
                    pair.id, pair.width
                ));
                None
            }
            Err(PinchFailure::TooNarrow { min, .. }) => {
                tally.too_narrow = true;
                tally.note(format!(
                    "{}: width {:.4} m is below the posture's narrowest pinch {min:.4} m",
                    pair.id, pair.width
                ));
                None
            }
        }
    }

    /// The candidates of one pair: its pinch shape (contact, the openings
    /// tried while reaching, widest first, and a little narrower than the
    /// object) if the posture spans it within the hand's depth, then each
    /// hand orientation that lays the pinch line along either direction of
    /// the pair's axis, a round pair's turned to each of its azimuths
    /// ([`OpposablePair::azimuths`]) that does not face the table.
    fn pair_candidates(&self, pair: OpposablePair, tally: &mut Tally, out: &mut Vec<Candidate>) {
        let m = self.input.setting.model;
        let table = &self.table;
        let Some(s_contact) = self.contact_fraction(&pair, tally) else {
            return;
        };
        tally.fits = true;
        let width = pair.width + 2.0 * TARGET_GAP_M;
        // Openings to try while reaching, widest first (maximum grip aperture).
        let s_open: Vec<f32> = APERTURE_MARGINS_M
            .iter()
            .map(|mg| {
                table
                    .find(m, &self.geom, (width + mg).min(table.lengths[0]))
                    .unwrap_or(0.0)
            })
            .collect();
        let narrowest = table.lengths[table.lengths.len() - 1];
        let s_closed = table
            .find(m, &self.geom, (width - CLOSED_MARGIN_M).max(narrowest))
            .unwrap_or(1.0);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let pinch = self
            .geom
            .measure(m, &Pose::IDENTITY, &table.state(m, s_contact), &mut poses);
        let depth = -pinch.centre.y - m.palm_extent(-Vec3::Y);
        let depth_limit = hand_depth(m);
        if depth > depth_limit {
            tally.note(format!(
                "{}: pinch midpoint {depth:.3} m from the palm, deeper than the hand {depth_limit:.3} m",
                pair.id
            ));
            return;
        }
        // For the table-top rolls: the contact shape, the least open one and
        // one a little narrower than the object, so the tips stay low all the way.
        let ups = if self.input.setting.resting() {
            let shapes: Vec<Vec<Pose>> = [s_contact, s_open[s_open.len() - 1], s_closed]
                .iter()
                .map(|&s| {
                    let mut p = vec![Pose::IDENTITY; m.joints.len()];
                    m.hand_poses_from_wrist(&Pose::IDENTITY, &table.state(m, s), &mut p);
                    p
                })
                .collect();
            let half = half_extent(self.input.setting.shape, &self.input.setting.pose, Vec3::Y);
            // One scan serves either way along every level axis (its score is
            // the hand's own); it starts from the roll the pinch line's
            // shortest turn onto the pair's axis leaves.
            let from = Quat::from_rotation_arc(pinch.dir, pair.axis).conjugate() * Vec3::Y;
            table_ups(m, &self.geom, &shapes, pinch.centre, half, pinch.dir, from)
        } else {
            Vec::new()
        };
        // A round pair at every diameter: any is an opposition vector.
        for pair in pair.azimuths() {
            if self.faces_the_table(&pair) {
                continue;
            }
            let shape = PairShape {
                pair,
                s_contact,
                s_open: s_open.clone(),
                pinch,
                depth,
                ups: ups.clone(),
            };
            for sign in [1.0, -1.0] {
                self.orientations(&shape, pair.axis * sign, out);
            }
        }
    }

    /// The hand orientations that lay the pinch line along `axis`: for an
    /// object on the table the best table-top rolls first, then the finger
    /// row (hand z) along each of the face's directions, then rolls in
    /// [`ROLL_STEPS`] steps; each that comes from the side or above, with its cost.
    fn orientations(&self, shape: &PairShape, axis: Vec3, out: &mut Vec<Candidate>) {
        let setting = &self.input.setting;
        let start = setting.start_wrist;
        let pinch = &shape.pinch;
        let align = Quat::from_rotation_arc(pinch.dir, axis);
        let rolls = (0..ROLL_STEPS).map(|k| {
            let a = k as f32 * std::f32::consts::TAU / ROLL_STEPS as f32;
            (Quat::from_axis_angle(axis, a) * align).normalize()
        });
        let along_faces = face_axes(&shape.pair)
            .into_iter()
            .map(|z| frame_rotation(pinch.dir, Vec3::Z, axis, z));
        // Table-top rolls: each of the scan's "up"s turned to the world's.
        let low: Vec<Quat> = if setting.resting() && axis.y.abs() <= LEVEL_AXIS_Y {
            (shape.ups.iter())
                .map(|&(u, tilt)| {
                    let level = Quat::from_axis_angle(pinch.dir.cross(u).normalize(), tilt);
                    (frame_rotation(pinch.dir, u, axis, Vec3::Y) * level).normalize()
                })
                .collect()
        } else {
            Vec::new()
        };
        let lows = low.len();
        for (n, rotation) in low.into_iter().chain(along_faces).chain(rolls).enumerate() {
            let dorsal = rotation * Vec3::Y;
            // The hand comes from the side or above, never from below or round the far side.
            if dorsal.y < LOWEST_DORSAL_Y || !setting.approaches_from_near_side(dorsal) {
                continue;
            }
            let wrist_t = setting.pose.translation - rotation * pinch.centre;
            let translation = (wrist_t - start.translation).length();
            let rot = rotation_angle_between(start.rotation, rotation);
            out.push(Candidate {
                pair: shape.pair,
                axis,
                line: OppositionLine::of(&shape.pair, axis),
                rotation,
                s_contact: shape.s_contact,
                s_open: shape.s_open.clone(),
                centre: pinch.centre,
                depth: shape.depth,
                preferred: setting.prefer.admits(dorsal),
                // Table-top rolls rise straight up off the table.
                lift: if n < lows { Vec3::Y } else { dorsal },
                cost: translation + ROTATION_COST_M_PER_RAD * rot,
            });
        }
    }

    /// The state a fraction `s` along the posture path: the hand opens while
    /// reaching; in a lateral pinch the index, the anvil, already takes its
    /// contact shape (`contact_state`) and only the thumb opens.
    pub(super) fn open_at(&self, s: f32, contact_state: &[f32]) -> Vec<f32> {
        let m = self.input.setting.model;
        let mut q = self.table.state(m, s);
        if self.input.site == ContactSite::Side {
            for d in self.input.vf2 {
                for i in m.digit_dofs(*d) {
                    q[i] = contact_state[i];
                }
            }
        }
        q
    }

    /// How far out along `up` the wrist of candidate `c`, centred at
    /// `centred`, is tried: a ladder of steps and, lifting off the table,
    /// the lifts that just clear it by `table_clearance` (for a thin object
    /// the window between clearing the table and still reaching past the
    /// near face is narrower than a step; both the contact shape and the
    /// least open shape must clear it), nearest first.
    fn lifts(&self, c: &Candidate, centred: &Pose, contact_state: &[f32], table_clearance: f32) -> Vec<f32> {
        let m = self.input.setting.model;
        let up = c.lift;
        let mut lifts: Vec<f32> = (0..=LIFT_STEPS).map(|k| k as f32 * LIFT_STEP_M).collect();
        if up.y > LIFT_UP_Y {
            let mut poses = vec![Pose::IDENTITY; m.joints.len()];
            let least_open = self.open_at(c.s_open[c.s_open.len() - 1], contact_state);
            for q in [contact_state, &least_open] {
                m.hand_poses_from_wrist(centred, q, &mut poses);
                let lowest = (0..m.segments.len())
                    .map(|s| height_above_table(&m.segments[s].shape, &m.segment_pose(s, &poses)))
                    .fold(f32::INFINITY, f32::min);
                if lowest < table_clearance {
                    let clear = (table_clearance - lowest) / up.y;
                    lifts.extend((0..FINE_LIFTS).map(|j| clear + j as f32 * FINE_LIFT_STEP_M));
                }
            }
            lifts.sort_by(f32::total_cmp);
        }
        lifts
    }

    /// Where candidate `c`'s wrist goes, the opening it reaches with and
    /// how far above the table it keeps the hand: the pinch line through the
    /// object's centre, or moved out along the lift (toward the object's
    /// near face) until the palm, the fingers outside the virtual fingers
    /// and the table are clear in the contact shape and an opening, as long
    /// as the contact segments still reach past that face. The table is
    /// kept [`TABLE_CLEARANCE_M`] off; lifting off it from an object resting
    /// there, [`NEAR_TABLE_CLEARANCE_M`] where no lift clears that. None
    /// when no lift places it.
    pub(super) fn place(&self, c: &Candidate, contact_state: &[f32]) -> Option<(Pose, f32, f32)> {
        let near = c.lift.y > LIFT_UP_Y && self.input.setting.resting();
        let clearances: &[f32] = if near {
            &[TABLE_CLEARANCE_M, NEAR_TABLE_CLEARANCE_M]
        } else {
            &[TABLE_CLEARANCE_M]
        };
        clearances
            .iter()
            .find_map(|&t| self.place_clear_of(c, contact_state, t).map(|(wrist, s)| (wrist, s, t)))
    }

    /// [`PinchSearch::place`] keeping every segment `table_clearance` above the table.
    fn place_clear_of(&self, c: &Candidate, contact_state: &[f32], table_clearance: f32) -> Option<(Pose, f32)> {
        let (input, m) = (self.input, self.input.setting.model);
        let centred = Pose::new(input.setting.pose.translation - c.rotation * c.centre, c.rotation);
        let dorsal = c.rotation * Vec3::Y;
        let up = c.lift;
        let half = half_extent(input.setting.shape, &input.setting.pose, up);
        let near_face = input.setting.pose.translation.dot(up) + half;
        let overlap = lift_overlap(half);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        for lift in self.lifts(c, &centred, contact_state, table_clearance) {
            let wrist = Pose::new(centred.translation + up * lift, c.rotation);
            m.hand_poses_from_wrist(&wrist, contact_state, &mut poses);
            let reach = std::iter::once(&self.geom.vf1)
                .chain(&self.geom.vf2)
                .map(|s| {
                    m.segments[s.segment]
                        .shape
                        .support_point(&m.segment_pose(s.segment, &poses), -up)
                        .dot(up)
                })
                .fold(f32::NEG_INFINITY, f32::max);
            if reach > near_face - overlap {
                break;
            }
            let mut clear = |q: &[f32], opening: bool| {
                is_clear(
                    input,
                    &self.geom,
                    &self.contact_digits,
                    &wrist,
                    q,
                    (opening, table_clearance),
                    &mut poses,
                )
            };
            if !clear(contact_state, false) {
                continue;
            }
            let open_ok = |s: f32, clear: &mut dyn FnMut(&[f32], bool) -> bool| {
                let q = self.open_at(s, contact_state);
                clear(&q, self.berthed_opening())
                    && (input.site != ContactSite::Side || approach_is_clear(input, &wrist, dorsal, &q))
            };
            if let Some(&s) = c.s_open.iter().find(|&&s| open_ok(s, &mut clear)) {
                return Some((wrist, s));
            }
        }
        None
    }

    /// Candidate `c` judged ([`PinchSearch::judge`]) closed at `wrist` from
    /// `arrived`: where Preshape stops short of the opening (a step into the
    /// object or the table refused), the digits close from where it left them.
    pub(super) fn closes_from(&self, c: &Candidate, wrist: &Pose, arrived: &[f32]) -> Result<(), Refusal> {
        let (closed, all_touch) = self.dry_run(wrist, arrived);
        self.judge(c, wrist, &closed, all_touch)
    }

    /// Whether the opening must keep Preshape's berth off the object
    /// ([`is_clear`]): a pad pinch takes its opening as the hand arrives; a
    /// lateral pinch is shaped before its straight approach, far from it,
    /// and comes in with the index, its anvil, already in contact shape.
    fn berthed_opening(&self) -> bool {
        self.input.site != ContactSite::Side
    }

    /// Whether candidate `c`'s pinch, closed at `wrist` into `closed`, is
    /// one to take: every digit on the object (`all_touch`) and the closed
    /// pinch line within [`ALIGNMENT_GOAL_DEG`] of the opposition vector;
    /// else why not.
    pub(super) fn judge(&self, c: &Candidate, wrist: &Pose, closed: &[f32], all_touch: bool) -> Result<(), Refusal> {
        if !all_touch {
            return Err(Refusal::NotHeld {
                reason: "not every digit of the pinch closes on the object".into(),
                on_table: false,
            });
        }
        let m = self.input.setting.model;
        let off_deg = pinch_alignment_deg(m, &self.geom, wrist, closed, &c.line);
        if off_deg > ALIGNMENT_GOAL_DEG {
            return Err(Refusal::PinchLineOff { off_deg });
        }
        Ok(())
    }

    /// Closes the virtual fingers from `open_state` at `wrist` as WrapContact
    /// will, to see that every one touches, and turns the hand about the
    /// object so the closed pinch line, not only the planned one, lies along
    /// the opposition vector: the whole turn or half of it, while that keeps
    /// the hand clear and no contact is lost. The turned hand is judged in
    /// the shapes it takes there, its opening and the closed state the dry
    /// run reaches (the contact shape, where the posture path matches the
    /// object's width, is a planning measure: a turned prismatic pinch of a
    /// glass would press its index's proximal phalanx into the glass in it
    /// while the closing stops that phalanx on the surface). Returns the
    /// wrist, the closed state and whether every digit stopped on the object.
    pub(super) fn align_closed(
        &self,
        c: &Candidate,
        (wrist, table_clearance): (Pose, f32),
        open_state: &[f32],
    ) -> (Pose, Vec<f32>, bool) {
        let (input, m) = (self.input, self.input.setting.model);
        let mut poses = vec![Pose::IDENTITY; m.joints.len()];
        let (closed, all_touch) = self.dry_run(&wrist, open_state);
        let (mut wrist, mut closed, mut all_touch) = (wrist, closed, all_touch);
        for _ in 0..ALIGN_ITERATIONS {
            let p = self.geom.measure(m, &wrist, &closed, &mut poses);
            let off = c.line.misalignment(p.dir);
            if off < ALIGNED_DEG.to_radians() {
                break;
            }
            let full = Quat::from_rotation_arc(p.dir, c.line.target(p.dir));
            let pivot = input.setting.pose.translation;
            let step = TURN_FRACTIONS.iter().find_map(|&f| {
                let turn = Quat::IDENTITY.slerp(full, f);
                let turned = Pose::new(
                    pivot + turn * (wrist.translation - pivot),
                    (turn * wrist.rotation).normalize(),
                );
                let clear = is_clear(
                    input,
                    &self.geom,
                    &self.contact_digits,
                    &turned,
                    open_state,
                    (self.berthed_opening(), table_clearance),
                    &mut poses,
                );
                let swept = input.site != ContactSite::Side
                    || approach_is_clear(input, &turned, turned.rotation * Vec3::Y, open_state);
                if !clear || !swept {
                    return None;
                }
                let (q, t) = self.dry_run(&turned, open_state);
                let better = c.line.misalignment(self.geom.measure(m, &turned, &q, &mut poses).dir) < off;
                (better && (t || !all_touch)).then_some((turned, q, t))
            });
            match step {
                Some(s) => (wrist, closed, all_touch) = s,
                None => break,
            }
        }
        (wrist, closed, all_touch)
    }

    /// Closes the digits from `open` at the grasp pose as WrapContact does
    /// (the same step, [`close_until_stopped`]); the closed state and
    /// whether every digit ended on the object (stopped by it, or by the
    /// table while touching it: [`on_the_object`], as WrapContact judges).
    fn dry_run(&self, wrist: &Pose, open: &[f32]) -> (Vec<f32>, bool) {
        let input = self.input;
        let scene = WrapScene {
            model: input.setting.model,
            wrist: *wrist,
            object: input.setting.shape,
            object_pose: input.setting.pose,
            posture: input.posture_state,
        };
        let mut q = open.to_vec();
        let mut wraps: Vec<DigitWrap> = self
            .contact_digits
            .iter()
            .map(|&d| DigitWrap::new(d, closing_mode(d, input.site)))
            .collect();
        close_until_stopped(
            &scene,
            &mut q,
            &mut wraps,
            input.setting.close_step,
            dry_run_ticks(input.setting.close_step),
        );
        // The hand's poses only for a digit the table or a limit stopped.
        let m = input.setting.model;
        let (shape, pose) = (input.setting.shape, &input.setting.pose);
        let poses = std::cell::OnceCell::new();
        let touches = |d| {
            let poses = poses.get_or_init(|| {
                let mut p = vec![Pose::IDENTITY; m.joints.len()];
                m.hand_poses_from_wrist(wrist, &q, &mut p);
                p
            });
            member_gap(m, poses, Some(d), shape, pose) <= CONTACT_REPORT_M
        };
        let all = wraps.iter().all(|w| on_the_object(w, touches));
        (q, all)
    }
}

/// One pair's pinch shape, shared by its candidate orientations.
struct PairShape {
    pair: OpposablePair,
    s_contact: f32,
    s_open: Vec<f32>,
    /// The pinch line at contact, hand frame.
    pinch: Pinch,
    depth: f32,
    /// The table-top rolls' "up" directions, hand frame, best first, each
    /// with its levelling tilt about `pinch.dir x up`, radians.
    ups: Vec<(Vec3, f32)>,
}

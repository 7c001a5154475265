//! The scenario's checks: the start outside every object and every step's
//! end within reach, followed as the steps are written (what a user can
//! fix), with the steps' own refusals (a press with nothing below, a push
//! with nothing to push on).

use super::{Loader, Merged};
use crate::config::diagnostic::ConfigError;
use crate::geometry::Geometry;
use crate::params::span::Location;
use crate::signals::Vec3;
use crate::world::scenario::{slide_offset, Action, Scenario};
use crate::world::solid::Solid;
use crate::world::{Grasped, Shape, World};

/// True when the grasped cube centred at `p` shares more than a millimetre
/// of volume with `shape` (outside its pocket): resting on a surface or
/// standing in a pocket is fine.
fn starts_inside(shape: &Shape, p: [f64; 3], grasped: &Grasped) -> bool {
    const SLACK: f64 = 1e-3;
    let half = grasped.size / 2.0;
    let cube = Solid::aligned(Vec3::from(p), Vec3::repeat(half));
    if shape.solid().penetration(&cube) <= SLACK {
        return false;
    }
    match shape.geometry(grasped) {
        Geometry::Plane(_) | Geometry::Free => true,
        // Inside the pocket's column (open upwards), above its floor, is not
        // inside the block.
        Geometry::Cavity(c) => {
            let p = Vec3::from(p);
            !(c.in_column(&p, SLACK) && p.z >= c.floor - SLACK)
        }
    }
}

impl Loader {
    /// The scenario's nominal path: the start outside every object, and
    /// the start and where each step ends within reach (the operator's own
    /// plan knows the contact heights; this follows the steps as written,
    /// which is what a user can fix).
    pub(super) fn check_scenario(
        &self,
        scenario: &Scenario,
        world: &World,
    ) -> Result<(), ConfigError> {
        let reach = world.robot_reach;
        let located = |location: &Option<Location>, field: String, what: &str, p: [f64; 3]| {
            if p.iter().any(|c| !c.is_finite()) {
                // A NaN compares false with the reach, and passed.
                return Some(
                    self.error_at(
                        location,
                        format!(
                            "{what} ({}, {}, {}), which is not a position: every component must be finite",
                            p[0], p[1], p[2]
                        ),
                    )
                    .field(field)
                    .label("not a position"),
                );
            }
            let d = p.iter().map(|c| c * c).sum::<f64>().sqrt();
            (d > reach).then(|| {
                self.error_at(location, format!("{what} ({:.3}, {:.3}, {:.3}), {d:.3} m from the robot base, beyond its reach of {reach} m", p[0], p[1], p[2]))
                    .field(field)
                    .label("out of reach")
                    .help("positions are the object centre in the world frame, whose origin is the robot base; see world.robot_reach")
            })
        };
        let start = scenario.start.value;
        if let Some(e) = located(
            &scenario.start.location,
            "scenario.start".into(),
            "the start is at",
            start,
        ) {
            return Err(e);
        }
        let half = world.grasped.size / 2.0;
        for o in &world.objects {
            if starts_inside(&o.shape, start, &world.grasped) {
                return Err(self
                    .error_at(
                        &scenario.start.location,
                        format!(
                            "the start ({}, {}, {}) puts the grasped object inside `{}`",
                            start[0], start[1], start[2], o.id
                        ),
                    )
                    .field("scenario.start")
                    .label("inside an object")
                    .help(format!("the object centre must be at least half the object's size ({half} m) outside every object; resting on a surface is fine")));
            }
        }
        let mut at = start;
        // Whether any step moves or takes time: one that neither would
        // run no tick at all and write an empty report.
        let mut eventful = false;
        for (i, step) in scenario.steps.iter().enumerate() {
            let n = i + 1;
            eventful |= match &step.value {
                Action::MoveTo { target, .. } => target.value != at,
                Action::Slide { distance, .. } => *distance != 0.0,
                Action::PushAgainst { .. } => true,
                Action::PushSide { force, .. } => *force != 0.0,
                Action::PressDown { force, duration } => *force > 0.0 || *duration > 0.0,
                Action::Hold { duration } | Action::Wait { duration } => *duration > 0.0,
                Action::Lift { .. } | Action::Insert { .. } | Action::Rub { .. } => true,
            };
            let (name, ends) = match &step.value {
                Action::MoveTo { target, .. } => {
                    at = target.value;
                    if let Some(e) = located(
                        &target.location,
                        format!("scenario.steps[{i}].MoveTo.target"),
                        &format!("step {n} (MoveTo) goes to"),
                        at,
                    ) {
                        return Err(e);
                    }
                    continue;
                }
                Action::Slide {
                    axis,
                    direction,
                    distance,
                    ..
                } => {
                    let Some(d) = slide_offset(*axis, *direction, *distance) else {
                        return Err(self
                            .error_at(
                                &step.location,
                                format!(
                                    "step {n} (Slide) gives {}: it slides along one of them",
                                    if axis.is_some() {
                                        "both an axis and a direction"
                                    } else {
                                        "neither an axis nor a direction"
                                    }
                                ),
                            )
                            .field(format!("scenario.steps[{i}].Slide"))
                            .help("write Slide(axis: X, distance: 0.1) or Slide(direction: (1.0, 0.0, 0.27), distance: 0.1)"));
                    };
                    (0..3).for_each(|k| at[k] += d[k]);
                    ("Slide", vec![at])
                }
                Action::PushAgainst { object, force, .. } => {
                    match world.approach(&object.value, Vec3::from(at)) {
                        Ok((touch, normal)) => {
                            let end = touch - normal * (force / scenario.operator.press_stiffness);
                            at = [end.x, end.y, end.z];
                            ("PushAgainst", vec![at])
                        }
                        Err(why) => {
                            let ids: Vec<&str> =
                                world.objects.iter().map(|o| o.id.as_str()).collect();
                            return Err(self
                                .error_at(
                                    &object.location,
                                    format!(
                                        "step {n} (PushAgainst) pushes against `{}` from ({:.3}, {:.3}, {:.3}): {why}",
                                        object.value, at[0], at[1], at[2]
                                    ),
                                )
                                .field(format!("scenario.steps[{i}].PushAgainst.object"))
                                .label("nothing to push on")
                                .help(format!(
                                    "push against a Surface from in front of its face (MoveTo there first); objects: {}",
                                    ids.join(", ")
                                )));
                        }
                    }
                }
                Action::Lift { height, .. } => {
                    at[2] += height;
                    ("Lift", vec![at])
                }
                Action::Insert { depth, .. } => {
                    at[2] -= depth;
                    ("Insert", vec![at])
                }
                Action::PressDown { .. } => {
                    if world.rest_height(at[0], at[1]).is_none() {
                        return Err(self
                            .error_at(
                                &step.location,
                                format!(
                                    "step {n} (PressDown) presses down at ({:.3}, {:.3}), where nothing lies below",
                                    at[0], at[1]
                                ),
                            )
                            .field(format!("scenario.steps[{i}].PressDown"))
                            .label("nothing below")
                            .help("move over a surface or into a pocket first (MoveTo), or press where an object is"));
                    }
                    continue;
                }
                Action::PushSide { axis, force } => {
                    // The scripted hand gives way by the push over its
                    // stiffness, as the operator plans it.
                    at[axis.index()] += force / scenario.operator.press_stiffness;
                    ("PushSide", vec![at])
                }
                Action::Rub {
                    axis, amplitude, ..
                } => {
                    let (mut plus, mut minus) = (at, at);
                    plus[axis.index()] += amplitude;
                    minus[axis.index()] -= amplitude;
                    ("Rub", vec![plus, minus])
                }
                _ => continue,
            };
            for p in ends {
                if let Some(e) = located(
                    &step.location,
                    format!("scenario.steps[{i}].{name}"),
                    &format!(
                        "step {n} ({name}) {}",
                        if name == "Rub" {
                            "swings to"
                        } else {
                            "ends at"
                        }
                    ),
                    p,
                ) {
                    return Err(e);
                }
            }
        }
        if !eventful {
            return Err(self
                .error_at(
                    &scenario.start.location,
                    "the scenario's steps neither move nor take time: the run would have no tick",
                )
                .field("scenario.steps")
                .help("give it a step that moves the object or a Hold with a duration"));
        }
        Ok(())
    }
}

impl Loader {
    /// The scenario, if the environment has one, complete and checked
    /// against `world`; `top` is the file's start.
    pub(super) fn resolve_scenario(
        &self,
        merged: &Merged,
        world: &World,
        top: &Option<Location>,
    ) -> Result<Option<Scenario>, ConfigError> {
        let scenario = match &merged.scenario {
            Some(doc) => {
                let at = self
                    .section_at(merged.written_in.get("scenario"), "scenario")
                    .or(top.clone());
                let missing = |field: &str, help: &str| {
                    self.error_at(&at, format!("the scenario has no `{field}`"))
                        .field(format!("scenario.{field}"))
                        .help(help.to_string())
                };
                let scenario = crate::world::scenario::Scenario {
                    start: doc.start.clone().ok_or_else(|| {
                        missing("start", "give the object's centre at the start, e.g. `start: (0.35, -0.15, 0.44)`, here or in an included file")
                    })?,
                    operator: doc.operator,
                    steps: doc.steps.clone().ok_or_else(|| {
                        missing("steps", "give the operator's steps, e.g. `steps: [Hold(duration: 1.0)]`, here or in an included file")
                    })?,
                };
                self.check_scenario(&scenario, world)?;
                Some(scenario)
            }
            None => None,
        };
        Ok(scenario)
    }
}

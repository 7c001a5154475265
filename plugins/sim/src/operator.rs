//! The scripted operator's plan: a scenario compiled, at configure time, into
//! straight-line segments of the intended object position in slave space.
//!
//! The operator sees the remote scene (as the thesis's operator watched the
//! robot): to press down it looks up what lies below and aims
//! `force / press_stiffness` past the resting height; it cannot feel how hard
//! it really presses unless forces are rendered on the master.

use mmt_framework::signals::Vec3;
use mmt_framework::world::scenario::{slide_offset, Action, Operator, Scenario};
use mmt_framework::world::World;

/// Time over which a side push or a release is applied, s.
const EASE: f64 = 0.3;

/// One straight-line piece of the plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Intended position at the start, m.
    pub from: Vec3,
    /// Intended position at the end, m.
    pub to: Vec3,
    /// Duration, s.
    pub duration: f64,
    /// Index of the scenario step it comes from.
    pub step: usize,
}

/// The compiled scenario.
#[derive(Clone, Debug)]
pub struct Plan {
    segments: Vec<Segment>,
    ends: Vec<f64>,
    cursor: usize,
}

struct Builder<'a> {
    op: Operator,
    world: &'a World,
    cur: Vec3,
    press: f64,
    rest: Option<f64>,
    side: Vec3,
    segments: Vec<Segment>,
    step: usize,
}

impl Builder<'_> {
    fn to(&mut self, to: Vec3, speed: Option<f64>) {
        let speed = speed.unwrap_or(self.op.speed);
        let duration = (to - self.cur).norm() / speed;
        self.timed(to, duration);
    }

    fn timed(&mut self, to: Vec3, duration: f64) {
        if duration > 0.0 {
            self.segments.push(Segment {
                from: self.cur,
                to,
                duration,
                step: self.step,
            });
        }
        self.cur = to;
    }

    fn release(&mut self) {
        let to = self.cur + Vec3::z() * self.press - self.side;
        self.press = 0.0;
        self.side = Vec3::zeros();
        self.timed(to, EASE);
    }
}

impl Plan {
    /// Compiles `scenario` over `world`; fails when a press has nothing below it.
    pub fn compile(scenario: &Scenario, world: &World) -> Result<Plan, String> {
        let mut b = Builder {
            op: scenario.operator,
            world,
            cur: Vec3::from(scenario.start.value),
            press: 0.0,
            rest: None,
            side: Vec3::zeros(),
            segments: Vec::new(),
            step: 0,
        };
        for (i, action) in scenario.steps.iter().map(|s| &s.value).enumerate() {
            b.step = i;
            match action {
                Action::MoveTo { target, speed } => {
                    b.press = 0.0;
                    b.side = Vec3::zeros();
                    b.rest = None;
                    b.to(Vec3::from(target.value), *speed);
                }
                Action::PressDown { force, duration } => {
                    let rest = b.world.rest_height(b.cur.x, b.cur.y).ok_or_else(|| {
                        // 1-based, as the loader's check and a reader count steps.
                        format!("scenario step {} (PressDown) presses down at ({:.3}, {:.3}), where nothing lies below", i + 1, b.cur.x, b.cur.y)
                    })?;
                    b.press = force / b.op.press_stiffness;
                    b.rest = Some(rest);
                    b.to(Vec3::new(b.cur.x, b.cur.y, rest - b.press), None);
                    b.timed(b.cur, *duration);
                }
                Action::Slide {
                    axis,
                    direction,
                    distance,
                    speed,
                } => {
                    let d = slide_offset(*axis, *direction, *distance).ok_or_else(|| {
                        format!(
                            "scenario step {} (Slide) needs an axis or a direction, not both",
                            i + 1
                        )
                    })?;
                    b.to(b.cur + Vec3::from(d), *speed);
                }
                Action::PushAgainst {
                    object,
                    force,
                    speed,
                } => {
                    let (touch, normal) =
                        b.world.approach(&object.value, b.cur).map_err(|why| {
                            format!(
                                "scenario step {} (PushAgainst) pushes against `{}`: {why}",
                                i + 1,
                                object.value
                            )
                        })?;
                    b.to(touch, *speed);
                    // Held as a side push: a Wait releases it.
                    let offset = -normal * (force / b.op.press_stiffness);
                    b.side += offset;
                    b.timed(b.cur + offset, EASE);
                }
                Action::Rub {
                    axis,
                    amplitude,
                    cycles,
                    speed,
                } => {
                    for _ in 0..*cycles {
                        for d in [*amplitude, -2.0 * amplitude, *amplitude] {
                            let mut to = b.cur;
                            to[axis.index()] += d;
                            b.to(to, *speed);
                        }
                    }
                }
                Action::Lift { height, speed } => {
                    let base = b.rest.unwrap_or(b.cur.z + b.press);
                    b.press = 0.0;
                    b.rest = None;
                    b.side = Vec3::zeros();
                    b.to(Vec3::new(b.cur.x, b.cur.y, base + height), *speed);
                }
                Action::Insert { depth, speed } => {
                    b.to(b.cur - Vec3::z() * *depth, *speed);
                }
                Action::PushSide { axis, force } => {
                    let mut offset = Vec3::zeros();
                    offset[axis.index()] = force / b.op.press_stiffness;
                    b.side += offset;
                    b.timed(b.cur + offset, EASE);
                }
                Action::Hold { duration } => b.timed(b.cur, *duration),
                Action::Wait { duration } => {
                    b.release();
                    b.timed(b.cur, *duration);
                }
            }
        }
        let mut t = 0.0;
        let ends = b
            .segments
            .iter()
            .map(|s| {
                t += s.duration;
                t
            })
            .collect();
        Ok(Plan {
            segments: b.segments,
            ends,
            cursor: 0,
        })
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.ends.last().copied().unwrap_or(0.0)
    }

    /// The segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The intended position at plan time `t`, s, and the scenario step it
    /// belongs to. Time only moves forward in a run, so the lookup walks on.
    pub fn at(&mut self, t: f64) -> (Vec3, Option<usize>) {
        while self.cursor < self.ends.len() && self.ends[self.cursor] < t {
            self.cursor += 1;
        }
        while self.cursor > 0 && self.ends[self.cursor - 1] >= t {
            self.cursor -= 1;
        }
        match self.segments.get(self.cursor) {
            Some(s) => {
                let begin = self.ends[self.cursor] - s.duration;
                let u = ((t - begin) / s.duration).clamp(0.0, 1.0);
                (s.from + (s.to - s.from) * u, Some(s.step))
            }
            None => (self.segments.last().map_or(Vec3::zeros(), |s| s.to), None),
        }
    }
}

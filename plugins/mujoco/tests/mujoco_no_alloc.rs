//! The MuJoCo rig's exchange allocates nothing once configured: the law's
//! Jacobians go into buffers made at configure time and MuJoCo works in
//! its `mjData` arena. A counting global allocator proves it, over a press,
//! a slide and a lift (contacts made and broken). It counts on the test's
//! own thread only: the harness's other threads are not the tick path, and
//! a global flag once counted four of their allocations on a CI machine.
#![cfg(feature = "mujoco")]

mod common;

use mmt_framework::plugin::{RobotCommand, RobotDriver, SimulatedRobot};
use mmt_framework::signals::Vec3;
use mmt_mujoco::{MujocoFranka, MujocoFrankaConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = COUNTING.try_with(|c| {
        if c.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

fn counting(on: bool) {
    COUNTING.with(|c| c.set(on));
}

// SAFETY: delegates to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn an_exchange_allocates_nothing() {
    let mut rig = common::rig(
        vec![common::table(0.23)],
        Vec3::new(0.45, 0.0, 0.1),
        MujocoFrankaConfig::default(),
    );
    let mut touched = 0;
    let exchange = |rig: &mut MujocoFranka, target: Vec3, hold: bool| {
        rig.exchange(&RobotCommand { target, hold }).unwrap()
    };
    // The counter works in this binary.
    counting(true);
    std::hint::black_box(vec![0u8; 8]);
    counting(false);
    assert!(ALLOCATIONS.with(|n| n.replace(0)) >= 1);
    counting(true);
    for k in 0..6000 {
        let target = match k {
            0..=1999 => Vec3::new(0.45, 0.0, 0.02),
            2000..=3999 => Vec3::new(0.45 + (k - 2000) as f64 * 5e-5, 0.0, 0.02),
            _ => Vec3::new(0.55, 0.0, 0.2),
        };
        exchange(&mut rig, target, k % 1000 == 999);
        if rig.ground_truth().unwrap().object.is_some() {
            touched += 1;
        }
    }
    counting(false);
    assert!(
        touched > 3000,
        "the object touched the table {touched} ticks"
    );
    let n = ALLOCATIONS.with(|n| n.get());
    assert_eq!(n, 0, "{n} allocations in 6000 exchanges");
}

//! The tick's side of both ends of the zenoh link allocates nothing: frames
//! are encoded and authenticated into stack buffers and handed over through
//! bounded lock-free queues; Zenoh's and the I/O threads allocate on their
//! own threads. A counting allocator, per thread, proves it.

use mmt_framework::plugin::{
    CommandMsg, Link, LinkEnds, LocalLink, RemoteLink, ReportMsg, RobotState, MAX_REPORTS,
};
use mmt_framework::signals::Vec3;
use mmt_zenoh::{ZenohLink, ZenohLinkConfig};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::time::{Duration, Instant};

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

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(|n| n.get());
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get()) - before
}

#[test]
fn the_counter_sees_an_allocation() {
    assert!(allocations_in(|| drop(std::hint::black_box(vec![1u8; 64]))) > 0);
}

#[test]
fn a_tick_of_either_end_does_not_allocate() {
    let dir = std::env::temp_dir().join(format!("mmt-zenoh-alloc-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let key = dir.join("link.key");
    mmt_framework::link_key::write_new_key(&key).unwrap();
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let config = ZenohLinkConfig {
        jitter_s: 0.002,
        loss: 0.01,
        ..ZenohLinkConfig::loopback(&format!("alloc-{port}"), &key.display().to_string(), port)
    };
    let ends = Box::new(ZenohLink::open(&config, LinkEnds::Both, 1).unwrap()).into_ends();
    let (mut local, mut remote) = (ends.local.unwrap(), ends.remote.unwrap());
    let start = Instant::now();
    let mut seq = 0;
    let mut tick =
        |local: &mut Box<dyn LocalLink>, remote: &mut Box<dyn RemoteLink>| -> (u64, u64) {
            seq += 1;
            let now = start.elapsed().as_secs_f64();
            let mut got = (0, 0);
            while local.receive_report(now).is_some() {
                got.1 += 1;
            }
            local
                .send_command(
                    now,
                    &CommandMsg {
                        seq,
                        sent: now,
                        target: Vec3::new(0.3, -0.1, 0.2),
                    },
                )
                .unwrap();
            while remote.receive_command(now).is_some() {
                got.0 += 1;
            }
            let report = ReportMsg {
                seq,
                sent: now,
                command: seq,
                state: RobotState::default(),
                estimates: [None; MAX_REPORTS],
                detection: None,
                truth: None,
                map: None,
            };
            remote.send_report(now, &report).unwrap();
            got
        };
    // Warm up until traffic flows both ways.
    let mut flowing = (0, 0);
    while (flowing.0 < 100 || flowing.1 < 100) && start.elapsed() < Duration::from_secs(10) {
        let g = tick(&mut local, &mut remote);
        flowing = (flowing.0 + g.0, flowing.1 + g.1);
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(flowing.0 >= 100 && flowing.1 >= 100, "{flowing:?}");
    let mut counted = (0, 0);
    let mut allocations = 0;
    for _ in 0..1000 {
        allocations += allocations_in(|| {
            let g = tick(&mut local, &mut remote);
            counted = (counted.0 + g.0, counted.1 + g.1);
        });
        std::thread::sleep(Duration::from_millis(1));
    }
    assert!(counted.0 > 500 && counted.1 > 500, "{counted:?}");
    assert_eq!(allocations, 0, "allocations in 1000 ticks of both ends");
}

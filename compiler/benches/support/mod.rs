//! Shared by the benches: a criterion measurement of the benchmark thread's CPU time, and
//! the `main` that runs a bench function both in wall time and in it.

use criterion::measurement::{Measurement, ValueFormatter, WallTime};
use std::time::Duration;

/// CPU time of the calling thread.
pub struct ThreadCpu {
    wall: WallTime,
}

impl Default for ThreadCpu {
    fn default() -> Self {
        ThreadCpu { wall: WallTime }
    }
}

fn thread_cpu_now() -> Duration {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID)");
    Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32)
}

impl Measurement for ThreadCpu {
    type Intermediate = Duration;
    type Value = Duration;
    fn start(&self) -> Duration {
        thread_cpu_now()
    }
    fn end(&self, start: Duration) -> Duration {
        thread_cpu_now().saturating_sub(start)
    }
    fn add(&self, a: &Duration, b: &Duration) -> Duration {
        *a + *b
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, v: &Duration) -> f64 {
        v.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        self.wall.formatter()
    }
}

/// `main` for a bench file whose `bench(c, group)` is generic over the measurement: runs it
/// as group `$wall` in wall time and as group `$cpu` in the thread's CPU time.
macro_rules! wall_and_cpu_main {
    ($bench:ident, $wall:literal, $cpu:literal) => {
        fn wall(c: &mut criterion::Criterion) {
            $bench(c, $wall);
        }
        fn cpu(c: &mut criterion::Criterion<support::ThreadCpu>) {
            $bench(c, $cpu);
        }
        criterion::criterion_group!(wall_time, wall);
        criterion::criterion_group! {
            name = cpu_time;
            config = criterion::Criterion::default().with_measurement(support::ThreadCpu::default());
            targets = cpu
        }
        criterion::criterion_main!(wall_time, cpu_time);
    };
}
pub(crate) use wall_and_cpu_main;

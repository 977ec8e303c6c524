//! `cargo bench`: the hot paths `mbsc bench` times, under divan (statistics, `--sample-count`,
//! a filter by name: `cargo bench --no-default-features -- sac`). Each benchmark is the same
//! workload as `mbsc bench`'s, set up once outside the timing.

use mbsc::bench::{Benchmark, Fixtures, workload};
use std::sync::OnceLock;
use strum::VariantArray;

fn fixtures() -> &'static Fixtures {
    static FX: OnceLock<Fixtures> = OnceLock::new();
    FX.get_or_init(|| Fixtures::load().expect("the Box2D demo data loads"))
}

#[divan::bench(args = Benchmark::VARIANTS, sample_count = 20)]
fn hot_path(bencher: divan::Bencher, b: &Benchmark) {
    let mut w = workload(*b, fixtures());
    let mut i = 0u64;
    bencher.bench_local(|| {
        (w.step)(i);
        i += 1;
    });
}

fn main() {
    divan::main();
}

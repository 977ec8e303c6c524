//! `cargo bench`: the same measurements as `mbsc bench` (one JSON object per line).

fn main() {
    let only = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    if let Err(e) = mbsc::bench::run(only.as_deref(), 1.0) {
        eprintln!("bench: {e}");
        std::process::exit(2);
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    mbsc::cli::main()
}

/// In a browser the page's script starts the game (`mbsc::view::web::start`) once the study server
/// has answered; `main` only keeps the entry points linked.
#[cfg(target_arch = "wasm32")]
fn main() {
    #[cfg(feature = "web")]
    let _ = mbsc::view::web::progress;
}

fn main() -> std::process::ExitCode {
    mbsc::cli::main()
}

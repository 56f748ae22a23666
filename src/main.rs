fn main() -> std::process::ExitCode {
    activepi::cli::main()
}

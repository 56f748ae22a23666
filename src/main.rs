//! The `activepi` command line: every subcommand is in [`activepi::cli`].

fn main() -> std::process::ExitCode {
    activepi::cli::main()
}

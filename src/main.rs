//! The `activepi` command line: it parses, prints and maps errors to exit codes; every
//! experiment, the run store and merging are the library's (docs/choices.md §4).

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}

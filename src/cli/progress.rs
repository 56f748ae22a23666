//! The command line's progress (docs/usage.md): a bar on a terminal, a few plain lines otherwise,
//! nothing with `--quiet`, all as observers of the library's [`Progress`].

use std::io::IsTerminal;

use activepi::report::progress::{Observer, Progress};
use indicatif::{ProgressBar, ProgressStyle};

/// An indicatif bar.
struct Bar(ProgressBar);

impl Observer for Bar {
    fn advanced(&self, done: u64, _total: u64) {
        self.0.set_position(done);
    }
    fn finished(&self) {
        self.0.finish_and_clear();
    }
}

/// Progress of `total` units labelled `label`: a bar on a terminal, plain lines otherwise, none
/// when `quiet`.
pub fn progress(label: &str, total: u64, quiet: bool) -> Progress {
    if quiet || !std::io::stderr().is_terminal() {
        return Progress::plain(label, total, quiet);
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(label.to_string());
    Progress::new(total, Box::new(Bar(bar)))
}

//! Terminal output while stages run: progress bars on a terminal, stage
//! lines and warnings (none of them with --quiet).

use crate::Common;

/// A bar of `len` steps, hidden with --quiet or --json or off a terminal.
pub(crate) fn progress_bar(common: &Common, len: u64, what: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if common.quiet || common.json || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template(&format!(
            "{what} {{bar:30}} {{pos}}/{{len}} {{msg}}"
        ))
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    bar
}

/// Terminal progress for `run`: bars for tiles and generations, one line per stage.
pub(crate) struct RunProgress<'a> {
    pub(crate) common: &'a Common,
    pub(crate) bar: Option<indicatif::ProgressBar>,
}

impl RunProgress<'_> {
    fn bar(&mut self, len: u64, what: &str) -> &indicatif::ProgressBar {
        if self.bar.as_ref().is_none_or(|b| b.length() != Some(len)) {
            if let Some(b) = self.bar.take() {
                b.finish_and_clear();
            }
            self.bar = Some(progress_bar(self.common, len, what));
        }
        self.bar.as_ref().expect("set")
    }
}

impl evroute::pipeline::Progress for RunProgress<'_> {
    fn tile(&mut self, i: usize, n: usize) {
        self.bar(n as u64, "tiles").set_position(i as u64);
    }
    fn drape(&mut self, done: usize, count: usize) {
        self.bar(count as u64, "stations").set_position(done as u64);
    }
    fn generation(&mut self, g: usize, max: usize) {
        self.bar(max as u64, "generations").set_position(g as u64);
    }
    fn warning(&mut self, message: &str) {
        if self.common.quiet {
            return;
        }
        match &self.bar {
            Some(b) => b.suspend(|| eprintln!("warning: {message}")),
            None => eprintln!("warning: {message}"),
        }
    }
    fn stage(&mut self, line: &evroute::pipeline::StageLine) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if !self.common.quiet && !self.common.json {
            let tag = if line.cached { " (cached)" } else { "" };
            println!(
                "{:9}{tag} {} [{:.2} s]",
                line.stage, line.summary, line.seconds
            );
        }
    }
}

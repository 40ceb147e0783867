//! Progress bars on standard error (hidden when it is not a terminal).

use indicatif::{ProgressBar, ProgressStyle};
use std::sync::Mutex;

/// A bar over `len` units of work, counted in `unit`.
pub fn bar(len: u64, unit: &str) -> ProgressBar {
    let style = ProgressStyle::with_template(&format!(
        "{{spinner}} [{{elapsed_precise}}] {{bar:40.cyan/blue}} {{pos}}/{{len}} {unit} (ETA {{eta}}) {{msg}}"
    ))
    .unwrap_or_else(|_| ProgressStyle::default_bar())
    .progress_chars("=> ");
    ProgressBar::new(len).with_style(style)
}

/// Shows the library's long set-up work (see `sph::interrupt`) as a bar,
/// one bar per piece of work, cleared when it is done.
pub fn show_long_work() {
    let current: Mutex<Option<(&'static str, ProgressBar)>> = Mutex::new(None);
    crate::interrupt::set_reporter(Box::new(move |what, done, total| {
        let mut current = current.lock().unwrap_or_else(|e| e.into_inner());
        if current.as_ref().is_none_or(|(w, _)| *w != what) {
            let shown = bar(total, "points");
            shown.set_message(what);
            *current = Some((what, shown));
        }
        if let Some((_, shown)) = current.as_ref() {
            shown.set_position(done);
            if done >= total {
                shown.finish_and_clear();
                *current = None;
            }
        }
    }));
}

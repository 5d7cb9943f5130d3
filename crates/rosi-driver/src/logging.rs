//! A minimal `log` backend for the crate's binaries: one line a record on stderr.

use log::{Level, Log, Metadata, Record};

struct StderrLogger {
    level: Level,
}

impl Log for StderrLogger {
    fn enabled(&self, metadata: &Metadata) -> bool {
        let target = metadata.target();
        let level = if target.starts_with("rosi") {
            self.level
        } else if target.starts_with("rustdds") {
            // RustDDS warns about every large UDP datagram.
            Level::Error
        } else {
            Level::Warn.min(self.level)
        };
        metadata.level() <= level
    }

    fn log(&self, record: &Record) {
        if self.enabled(record.metadata()) {
            eprintln!("[{} {}] {}", record.level(), record.target(), record.args());
        }
    }

    fn flush(&self) {}
}

/// Sends this crate's log records up to `level`, other crates' warnings and errors (RustDDS's
/// errors only) to stderr; a second call does nothing.
pub fn init_stderr(level: Level) {
    let logger: &'static StderrLogger = Box::leak(Box::new(StderrLogger { level }));
    if log::set_logger(logger).is_ok() {
        log::set_max_level(level.to_level_filter());
    }
}

//! Progress for the terminal (a bar with ETA) or for logs (a line every 10%), and the
//! logging set-up.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use parallax_core::render::ProgressSink;

pub fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_env("PARALLAX_LOG")
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let _ = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_target(false)
        .with_ansi(std::io::stderr().is_terminal())
        .with_writer(std::io::stderr)
        .without_time()
        .try_init();
}

pub enum Progress {
    Bar(Mutex<Option<ProgressBar>>),
    Log {
        total: AtomicU64,
        done: AtomicU64,
        next_report: AtomicU64,
        phase: Mutex<String>,
        start: Mutex<Instant>,
    },
}

impl Progress {
    pub fn for_stderr() -> Self {
        if std::io::stderr().is_terminal() {
            Progress::Bar(Mutex::new(None))
        } else {
            Progress::Log {
                total: AtomicU64::new(0),
                done: AtomicU64::new(0),
                next_report: AtomicU64::new(0),
                phase: Mutex::new(String::new()),
                start: Mutex::new(Instant::now()),
            }
        }
    }
}

impl ProgressSink for Progress {
    fn begin(&self, phase: &str, total: u64) {
        match self {
            Progress::Bar(bar) => {
                let b = ProgressBar::new(total);
                b.set_style(
                    ProgressStyle::with_template(
                        "{msg:>8} [{bar:40}] {percent:>3}% {elapsed_precise} ETA {eta}",
                    )
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
                );
                b.set_message(phase.to_string());
                *bar.lock().unwrap_or_else(|e| e.into_inner()) = Some(b);
            }
            Progress::Log { total: t, done, next_report, phase: p, start } => {
                t.store(total, Ordering::SeqCst);
                done.store(0, Ordering::SeqCst);
                next_report.store(total / 10, Ordering::SeqCst);
                *p.lock().unwrap_or_else(|e| e.into_inner()) = phase.to_string();
                *start.lock().unwrap_or_else(|e| e.into_inner()) = Instant::now();
                tracing::info!("{phase}: started");
            }
        }
    }

    fn advance(&self, amount: u64) {
        match self {
            Progress::Bar(bar) => {
                if let Some(b) = bar.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
                    b.inc(amount);
                }
            }
            Progress::Log { total, done, next_report, phase, start } => {
                let now = done.fetch_add(amount, Ordering::SeqCst) + amount;
                let total = total.load(Ordering::SeqCst).max(1);
                let next = next_report.load(Ordering::SeqCst);
                if now >= next
                    && next_report
                        .compare_exchange(next, next + total / 10, Ordering::SeqCst, Ordering::SeqCst)
                        .is_ok()
                {
                    let elapsed = start.lock().unwrap_or_else(|e| e.into_inner()).elapsed().as_secs_f64();
                    let frac = now as f64 / total as f64;
                    let eta = if frac > 0.0 { elapsed / frac - elapsed } else { 0.0 };
                    let p = phase.lock().unwrap_or_else(|e| e.into_inner()).clone();
                    tracing::info!("{p}: {:.0}% ({elapsed:.1} s, about {eta:.0} s left)", frac * 100.0);
                }
            }
        }
    }

    fn end(&self) {
        match self {
            Progress::Bar(bar) => {
                if let Some(b) = bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
                    b.finish_and_clear();
                }
            }
            Progress::Log { phase, start, .. } => {
                let elapsed = start.lock().unwrap_or_else(|e| e.into_inner()).elapsed().as_secs_f64();
                tracing::info!("{}: done in {elapsed:.2} s", phase.lock().unwrap_or_else(|e| e.into_inner()));
            }
        }
    }
}

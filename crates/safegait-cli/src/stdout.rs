//! Standard output for the subcommands ([`outln!`] and [`out!`]).

use std::fmt;
use std::io::{ErrorKind, Write};
use std::sync::atomic::{AtomicBool, Ordering};

/// Set once a write found stdout closed.
static CLOSED: AtomicBool = AtomicBool::new(false);

fn write(args: fmt::Arguments, newline: bool) {
    if CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut o = std::io::stdout().lock();
    let r = o
        .write_fmt(args)
        .and_then(|_| if newline { o.write_all(b"\n") } else { Ok(()) })
        .and_then(|_| o.flush());
    match r {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::BrokenPipe => CLOSED.store(true, Ordering::Relaxed),
        Err(e) => {
            eprintln!("error: cannot write to standard output: {e}");
            std::process::exit(i32::from(crate::EXIT_INPUT));
        }
    }
}

/// One line on stdout.
pub fn line(args: fmt::Arguments) {
    write(args, true);
}

/// Text on stdout.
pub fn text(args: fmt::Arguments) {
    write(args, false);
}

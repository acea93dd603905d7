//! Writing results to stdout. A closed pipe (the reader, e.g. `head`, has all it wants)
//! ends the program quietly with success, as Unix tools do, instead of the panic of
//! `println!`; any other write error ends it with a message.

use std::fmt::Arguments;
use std::io::{ErrorKind, Write};

pub fn write(args: Arguments<'_>) {
    finish(std::io::stdout().lock().write_fmt(args));
}

pub fn write_line(args: Arguments<'_>) {
    let mut out = std::io::stdout().lock();
    finish(out.write_fmt(args).and_then(|()| out.write_all(b"\n")));
}

fn finish(result: std::io::Result<()>) {
    match result {
        Ok(()) => {}
        Err(e) if e.kind() == ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => {
            eprintln!("error: cannot write to stdout: {e}");
            std::process::exit(1);
        }
    }
}

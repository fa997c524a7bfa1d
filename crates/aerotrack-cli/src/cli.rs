//! The command-line conventions every tool of aerotrack shares: a bad option or setting
//! is one line on stderr and exit code 2; any other failure is one line and exit code 1.
//! Standard output is written only through [`say`] and [`say_raw`]: a closed pipe
//! (`tool | head -1`) ends the program quietly with exit code 0, as Unix tools end, and any
//! other write error (a full disk, `> /dev/full`) with one line and exit code 1, never a
//! panic. The run's folders are locked and committed as a whole, so ending there loses
//! nothing already written.

use std::process::ExitCode;

use aerotrack_registry::ToolError;

/// Parses the command line; on a bad option prints a one-line error and exits with code 2
/// (`--help` still prints the full help and exits 0). A forced SIMD level
/// (`AEROTRACK_SIMD`) that is not a level or that this CPU lacks is a usage error too.
pub fn parse_args<T: clap::Parser>() -> T {
    match T::try_parse() {
        Ok(args) => {
            if let Err(message) = aerotrack_kernels::cpu::check_forced() {
                eprintln!("error: {}", one_line(message));
                std::process::exit(2);
            }
            args
        }
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                e.exit();
            }
            // clap's message runs until the first blank line (a required argument's name is
            // on the second line); the usage hint after it is dropped.
            let text = e.to_string();
            let line: Vec<&str> = text
                .lines()
                .take_while(|l| !l.trim().is_empty())
                .map(str::trim)
                .collect();
            let line = if line.is_empty() {
                "invalid arguments".to_string()
            } else {
                line.join(" ")
            };
            to_stderr(&one_line(line));
            std::process::exit(2);
        }
    }
}

/// The longest message a tool prints (a larger one is cut, saying how much was left out),
/// so that a huge value echoed in an error stays one readable line.
pub const MAX_MESSAGE: usize = 2_000;

fn one_line(message: impl std::fmt::Display) -> String {
    let text = message.to_string().replace('\n', " ");
    if text.len() <= MAX_MESSAGE {
        return text;
    }
    let mut cut = MAX_MESSAGE;
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{} … ({} more bytes)", &text[..cut], text.len() - cut)
}

fn to_stderr(line: &str) {
    use std::io::Write as _;
    // a closed stderr has nobody to tell
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Prints `error: {message}` on one line and returns exit code 2 (a usage or config error).
pub fn usage_error(message: impl std::fmt::Display) -> ExitCode {
    to_stderr(&format!("error: {}", one_line(message)));
    ExitCode::from(2)
}

/// Prints `error: {message}` on one line and returns exit code 1 (the work failed).
pub fn failure(message: impl std::fmt::Display) -> ExitCode {
    to_stderr(&format!("error: {}", one_line(message)));
    ExitCode::FAILURE
}

/// The exit for a failed write to standard output: 0 for a closed pipe (quietly), else
/// `error: stdout: …` and 1.
pub fn stdout_failed(e: &std::io::Error) -> ExitCode {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        ExitCode::SUCCESS
    } else {
        failure(format!("stdout: {e}"))
    }
}

/// Writes `text` to standard output and flushes it; on failure ends the program as
/// [`stdout_failed`] says (0 for a closed pipe, 1 with a message otherwise).
pub fn say_raw(text: impl std::fmt::Display) {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    if let Err(e) = write!(out, "{text}").and_then(|()| out.flush()) {
        let code = if e.kind() == std::io::ErrorKind::BrokenPipe {
            0
        } else {
            to_stderr(&format!("error: stdout: {e}"));
            1
        };
        std::process::exit(code);
    }
}

/// [`say_raw`] with a newline: the tools' `println!`.
pub fn say(text: impl std::fmt::Display) {
    say_raw(format_args!("{text}\n"));
}

/// Checks before any work that `dir` (the value of `option`) is a folder this process can
/// write: created if missing, and a probe file written and removed.
///
/// # Errors
/// [`ToolError::Usage`] naming the option, the path and the cause (exit code 2: the
/// option names a place the tool cannot write).
pub fn writable_dir(dir: &std::path::Path, option: &str) -> Result<(), ToolError> {
    let bad = |e: std::io::Error| {
        ToolError::Usage(format!(
            "{option} {}: not a writable folder ({e})",
            dir.display()
        ))
    };
    if dir.is_file() {
        return Err(ToolError::Usage(format!(
            "{option} {}: a file, not a folder",
            dir.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(bad)?;
    // a hidden `.tmp` name: what a kill leaves is no content of a result folder
    let probe = dir.join(format!(".write-probe-{}.tmp", std::process::id()));
    std::fs::write(&probe, b"").map_err(bad)?;
    std::fs::remove_file(&probe).map_err(bad)
}

/// The exit for `e`: [`usage_error`] when it is a usage or config error
/// ([`ToolError::is_usage`]), else [`failure`].
pub fn exit_with(e: &ToolError) -> ExitCode {
    if e.is_usage() {
        usage_error(e)
    } else {
        failure(e)
    }
}

//! How the command fails: an error with the exit code scripts can rely on.

use std::fmt;
use std::path::Path;
use std::process::ExitCode;

/// Why `facekit` stopped, which decides its exit code.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// 1: something failed while working (an output could not be written, a
    /// plugin failed at run time).
    Runtime,
    /// 2: the command line is wrong (clap's own errors exit with 2 too).
    Usage,
    /// 3: an input file is malformed (the message gives file:line:column).
    Invalid,
    /// 4: an input file or plugin does not exist or cannot be opened.
    Missing,
}

impl Kind {
    pub fn code(self) -> u8 {
        match self {
            Kind::Runtime => 1,
            Kind::Usage => 2,
            Kind::Invalid => 3,
            Kind::Missing => 4,
        }
    }
}

/// An error on its way to `main`.
pub struct Failure {
    pub kind: Kind,
    pub error: anyhow::Error,
}

impl Failure {
    pub fn new(kind: Kind, error: impl Into<anyhow::Error>) -> Failure {
        Failure {
            kind,
            error: error.into(),
        }
    }

    pub fn exit_code(&self) -> ExitCode {
        ExitCode::from(self.kind.code())
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The library errors already say file:line:column; the context
        // chain adds what we were doing.
        // A cause whose text the message already holds (a library error that
        // both says and keeps its cause) is not repeated.
        let mut said = self.error.to_string();
        write!(f, "error: {said}")?;
        for cause in self.error.chain().skip(1) {
            let text = cause.to_string();
            if !said.contains(&text) {
                write!(f, "\n  caused by: {text}")?;
                said = text;
            }
        }
        Ok(())
    }
}

pub type Result<T, E = Failure> = std::result::Result<T, E>;

/// A runtime failure with a message.
pub fn runtime(message: impl fmt::Display) -> Failure {
    Failure::new(Kind::Runtime, anyhow::anyhow!("{message}"))
}

/// A usage failure with a message.
pub fn usage(message: impl fmt::Display) -> Failure {
    Failure::new(Kind::Usage, anyhow::anyhow!("{message}"))
}

/// A malformed input: `error`'s Display carries the position.
pub fn invalid(error: impl Into<anyhow::Error>) -> Failure {
    Failure::new(Kind::Invalid, error)
}

/// Reads a whole input file (a regular file of bounded size).
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    facekit_io::read_file(path).map_err(crate::load::io_failure)
}

/// A frame the renderer cannot draw within its budget is a runtime failure.
impl From<facekit_render::RenderError> for Failure {
    fn from(e: facekit_render::RenderError) -> Failure {
        Failure::new(Kind::Runtime, e)
    }
}

/// Writes one line to stdout; a reader that closed the pipe ends the run
/// quietly (exit 0: it had what it wanted), any other failure is reported.
pub fn write_stdout_line(args: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_fmt(args).and_then(|()| out.write_all(b"\n")) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(i32::from(Kind::Runtime.code()));
    }
}

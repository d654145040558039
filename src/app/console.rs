//! The text a command prints: results for stdout, notes, warnings and errors for stderr,
//! gathered so the library can be called (and tested) without a terminal.

/// The lines a command prints: `stdout` for results, `stderr` for notes, warnings and errors.
#[derive(Debug, Default, Clone)]
pub struct ConsoleText {
    pub stdout: String,
    pub stderr: String,
}

impl ConsoleText {
    /// Adds a line to stdout.
    pub fn out(&mut self, line: impl AsRef<str>) {
        self.stdout.push_str(line.as_ref());
        self.stdout.push('\n');
    }

    /// Adds a line to stderr.
    pub fn err(&mut self, line: impl AsRef<str>) {
        self.stderr.push_str(line.as_ref());
        self.stderr.push('\n');
    }

    /// Adds another text after this one, stream by stream.
    pub fn append(&mut self, other: ConsoleText) {
        self.stdout.push_str(&other.stdout);
        self.stderr.push_str(&other.stderr);
    }
}

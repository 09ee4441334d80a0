use std::fmt;
use std::path::{Path, PathBuf};

/// One problem in a scene file, with where it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Problem {
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// 1-based column, where known.
    pub column: Option<usize>,
    /// The field, as a path (`swarms[1].robot.radius`), or `""` for syntax errors.
    pub field: String,
    /// A plain sentence.
    pub message: String,
}

/// Every problem found in one scene file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SceneError {
    /// The file.
    pub file: PathBuf,
    /// The problems, in file order where known.
    pub problems: Vec<Problem>,
}

impl SceneError {
    pub(crate) fn single(file: &Path, problem: Problem) -> Self {
        Self { file: file.to_path_buf(), problems: vec![problem] }
    }

    /// A problem with the file as a whole (no line, no field).
    pub(crate) fn whole_file(file: &Path, message: String) -> Self {
        Self::single(file, Problem { line: None, column: None, field: String::new(), message })
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(line) = self.line {
            write!(f, "line {line}")?;
            if let Some(column) = self.column {
                write!(f, ", column {column}")?;
            }
            write!(f, ": ")?;
        }
        if !self.field.is_empty() {
            write!(f, "`{}`: ", self.field)?;
        }
        write!(f, "{}", self.message)
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.problems.len();
        write!(f, "{}: {n} problem{}", self.file.display(), if n == 1 { "" } else { "s" })?;
        for problem in &self.problems {
            write!(f, "\n  {}: {problem}", self.file.display())?;
        }
        Ok(())
    }
}

impl std::error::Error for SceneError {}

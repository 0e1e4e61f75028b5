//! Errors of the physics side.

use std::path::PathBuf;

/// Everything that can go wrong turning a URDF file into a running simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The file could not be read.
    #[error("{}: cannot read file: {error}", shown(path))]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// The file is not well-formed XML.
    #[error("{path}:{line}:{column}: malformed XML: {message}")]
    Xml {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// The parser's message.
        message: String,
    },
    /// Well-formed XML that no URDF can be: elements nested deeper than any URDF needs,
    /// or a link or joint name given twice.
    #[error("{path}:{line}: {message}")]
    Structure {
        /// The file.
        path: PathBuf,
        /// 1-based line of the offending element.
        line: u32,
        /// What is wrong.
        message: String,
    },
    /// The XML is not a URDF document urdf-rs understands.
    #[error("{path}: not a valid URDF document: {message}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A value in the URDF is out of its valid range.
    #[error("{0}")]
    Invalid(Box<InvalidValue>),
    /// A link or joint the robot needs is not in the file.
    #[error("{path}: missing {element} `{name}` ({why})")]
    Missing {
        /// The file.
        path: PathBuf,
        /// `link` or `joint`.
        element: &'static str,
        /// The name looked for.
        name: String,
        /// Who needs it.
        why: String,
    },
    /// A joint has a type the robot cannot use there.
    #[error("{path}:{line}: joint `{name}` is {found}, expected {expected}")]
    JointType {
        /// The file.
        path: PathBuf,
        /// 1-based line of the joint element.
        line: u32,
        /// The joint.
        name: String,
        /// Its type in the file.
        found: String,
        /// The type(s) accepted.
        expected: String,
    },
    /// The engine did not create what the URDF describes (an internal inconsistency).
    #[error("{path}: engine setup failed: {message}")]
    Engine {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

/// Where and how a URDF value is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct InvalidValue {
    /// The file.
    pub path: PathBuf,
    /// 1-based line of the element (0 when unknown).
    pub line: u32,
    /// `link` or `joint`.
    pub element: &'static str,
    /// The element's name attribute.
    pub name: String,
    /// The offending field, e.g. `inertial/mass/value`.
    pub field: &'static str,
    /// The value found.
    pub value: String,
    /// What is expected.
    pub expected: String,
}

impl std::fmt::Display for InvalidValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}: {} `{}`: field `{}` = {}: expected {}",
            self.path.display(),
            self.line,
            self.element,
            self.name,
            self.field,
            self.value,
            self.expected
        )
    }
}

/// A path for a message: an empty one is shown as `""` so that the message still says which.
fn shown(path: &std::path::Path) -> String {
    if path.as_os_str().is_empty() {
        "\"\" (an empty file name)".into()
    } else {
        abbreviated(&path.display().to_string())
    }
}

/// Text echoed in an error, cut to a readable length: a number in scientific notation
/// when its decimal form is long (`1e300`, not 301 digits), anything else longer than 80
/// characters cut there with its full length said.
pub fn abbreviated(text: &str) -> String {
    const KEEP: usize = 80;
    if text.chars().count() <= KEEP {
        return text.to_string();
    }
    if let Ok(v) = text.trim().parse::<f64>() {
        return format!("{v:e}");
    }
    let cut: String = text.chars().take(KEEP).collect();
    format!("{cut}… ({} characters)", text.chars().count())
}

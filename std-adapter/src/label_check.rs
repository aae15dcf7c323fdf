//! Category names as a user types them (`lense teach --label`, `lense correct --label`),
//! checked before anything is stored: a name is echoed on terminals and written one per line
//! in tables and CSV files, and `unknown` is the answer for a view of no known category
//! (paper §3.2), so it cannot also be a category.

/// The answer for a view of no known category; reserved.
pub const UNKNOWN: &str = "unknown";

/// Why a label is refused.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LabelError {
    /// Empty, or only white space.
    #[error("the category name is empty")]
    Empty,
    /// `unknown` (any letter case) is the answer for no known category.
    #[error("`{UNKNOWN}` is the answer for a view of no known category and cannot name one")]
    Reserved,
    /// A control character (newline, tab, terminal escape...) at character `at`.
    #[error(
        "the category name has a control character ({escaped}) at character {at}: \
         names are printed in tables and on terminals"
    )]
    Control {
        /// 0-based character index.
        at: usize,
        /// The character, escaped (`\n`, `\u{1b}`).
        escaped: String,
    },
    /// Leading or trailing white space would make two names look alike.
    #[error("the category name starts or ends with white space")]
    Padded,
    /// Longer than the agent stores.
    #[error("the category name has {len} bytes, at most {max} fit")]
    TooLong {
        /// Bytes in the name.
        len: usize,
        /// Bytes a name may have.
        max: usize,
    },
}

/// Checks a category name given by a user: not empty, not [`UNKNOWN`], no control
/// characters, no surrounding white space, at most [`crate::agent::memory::HOST_NAME_BYTES`] bytes.
pub fn check_label(label: &str) -> Result<(), LabelError> {
    if label.trim().is_empty() {
        return Err(LabelError::Empty);
    }
    if let Some((at, c)) = label.chars().enumerate().find(|(_, c)| c.is_control()) {
        return Err(LabelError::Control {
            at,
            escaped: c.escape_default().to_string(),
        });
    }
    if label.trim() != label {
        return Err(LabelError::Padded);
    }
    if label.eq_ignore_ascii_case(UNKNOWN) {
        return Err(LabelError::Reserved);
    }
    let max = crate::agent::memory::HOST_NAME_BYTES;
    if label.len() > max {
        return Err(LabelError::TooLong {
            len: label.len(),
            max,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ordinary_names_pass() {
        for ok in ["mug", "coffee mug", "Tasse à café", "bowl_2", "缶"] {
            assert_eq!(check_label(ok), Ok(()), "{ok}");
        }
    }

    #[test]
    fn unknown_is_reserved() {
        for reserved in ["unknown", "Unknown", "UNKNOWN"] {
            assert_eq!(check_label(reserved), Err(LabelError::Reserved));
        }
        assert_eq!(check_label("unknown mug"), Ok(()));
    }

    #[test]
    fn control_characters_are_refused_and_shown_escaped() {
        let err = check_label("mug\nbowl").unwrap_err();
        assert_eq!(
            err,
            LabelError::Control {
                at: 3,
                escaped: "\\n".into()
            }
        );
        let err = check_label("red\x1b[31mmug").unwrap_err().to_string();
        assert!(err.contains("\\u{1b}") && !err.contains('\x1b'), "{err}");
        assert!(check_label("a\tb").is_err());
        assert!(check_label("a\u{85}b").is_err(), "C1 control");
        assert!(check_label("a\x7fb").is_err(), "DEL");
    }

    #[test]
    fn empty_padded_and_long_names_are_refused() {
        assert_eq!(check_label(""), Err(LabelError::Empty));
        assert_eq!(check_label("   "), Err(LabelError::Empty));
        assert_eq!(check_label(" mug"), Err(LabelError::Padded));
        let long = "m".repeat(crate::agent::memory::HOST_NAME_BYTES + 1);
        assert!(matches!(
            check_label(&long),
            Err(LabelError::TooLong { .. })
        ));
        assert_eq!(check_label(&long[1..]), Ok(()));
    }
}

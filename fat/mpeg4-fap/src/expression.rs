//! The 6 expressions of FAP 2 (`expression_select1/2`), with 0 the neutral
//! face (`reference/mpeg4-fba.md` §3.2).

/// One expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ExpressionInfo {
    /// 0..=6.
    pub number: u8,
    /// The standard's name, e.g. `joy`.
    pub name: &'static str,
    /// The standard's textual description.
    pub description: &'static str,
}

/// The largest expression number.
pub const MAX: u8 = 6;

/// The expressions; `EXPRESSIONS[n]` is expression `n`, entry 0 is neutral.
pub const EXPRESSIONS: [ExpressionInfo; 7] = [
    ExpressionInfo {
        number: 0,
        name: "neutral",
        description: "The neutral face.",
    },
    ExpressionInfo {
        number: 1,
        name: "joy",
        description: "The eyebrows are relaxed. The mouth is open and the mouth corners pulled back toward the ears.",
    },
    ExpressionInfo {
        number: 2,
        name: "sadness",
        description: "The inner eyebrows are bent upward. The eyes are slightly closed. The mouth is relaxed.",
    },
    ExpressionInfo {
        number: 3,
        name: "anger",
        description: "The inner eyebrows are pulled downward and together. The eyes are wide open. The lips are pressed against each other or opened to expose the teeth.",
    },
    ExpressionInfo {
        number: 4,
        name: "fear",
        description: "The eyebrows are raised and pulled together. The inner eyebrows are bent upward. The eyes are tense and alert.",
    },
    ExpressionInfo {
        number: 5,
        name: "disgust",
        description: "The eyebrows and eyelids are relaxed. The upper lip is raised and curled, often asymmetrically.",
    },
    ExpressionInfo {
        number: 6,
        name: "surprise",
        description: "The eyebrows are raised. The upper eyelids are wide open, the lower relaxed. The jaw is opened.",
    },
];

/// Expression `n` (0..=6).
pub fn info(n: usize) -> Option<&'static ExpressionInfo> {
    EXPRESSIONS.get(n)
}

/// The expression named `name` (ASCII case ignored).
pub fn by_name(name: &str) -> Option<&'static ExpressionInfo> {
    EXPRESSIONS
        .iter()
        .find(|e| e.name.eq_ignore_ascii_case(name.trim()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_and_names() {
        for (i, e) in EXPRESSIONS.iter().enumerate() {
            assert_eq!(e.number as usize, i);
        }
        assert_eq!(by_name("Surprise").unwrap().number, 6);
        assert_eq!(by_name("joy").unwrap().number, 1);
        assert!(by_name("boredom").is_none());
    }
}

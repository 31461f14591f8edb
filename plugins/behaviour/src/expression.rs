//! Expressions (FAP 2) in time: cues that start an expression, each rising
//! over [`EXPRESSION_RISE_US`] while the one before falls. fap-espeak uses
//! them for SSML marks named after expressions; the SMIL-Agent subset for
//! `affect`.

use mpeg4_fap::Expression;

/// An expression asked for by an SSML mark, from its time on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExpressionCue {
    /// When the mark is reached, in microseconds from the start.
    pub time_us: i64,
    /// The expression (0 neutral, 1 joy .. 6 surprise).
    pub expression: u8,
}

/// The expression a mark named `name` asks for: one of MPEG-4's expression
/// names (`joy`, `sadness`, `anger`, `fear`, `disgust`, `surprise`, and
/// `neutral` to end one), in any case. `None` for other marks.
pub fn expression_of_mark(name: &str) -> Option<u8> {
    mpeg4_fap::expression::EXPRESSIONS
        .iter()
        .find(|e| e.name.eq_ignore_ascii_case(name.trim()))
        .map(|e| e.number)
}

/// How long an expression takes to come in (and the one before to go).
pub const EXPRESSION_RISE_US: i64 = 300_000;
/// The intensity an expression reaches, of 63: a speaking face shows an
/// expression clearly without letting it hide the visemes.
pub const EXPRESSION_INTENSITY: f32 = 0.8;

/// FAP 2 at `time_us` for the cues so far (ascending by time): the latest
/// cue's expression rising over [`EXPRESSION_RISE_US`] while the one before
/// it falls. `None` before the first cue.
pub fn expression_at(cues: &[ExpressionCue], time_us: i64) -> Option<Expression> {
    let n = cues.partition_point(|c| c.time_us <= time_us);
    let current = cues.get(n.checked_sub(1)?)?;
    let rise = ((time_us - current.time_us) as f32 / EXPRESSION_RISE_US as f32).clamp(0.0, 1.0);
    let level = |w: f32| (w * EXPRESSION_INTENSITY * 63.0).round() as u8;
    let previous = n
        .checked_sub(2)
        .and_then(|i| cues.get(i))
        .map_or(0, |c| c.expression);
    // The neutral face has no intensity to fade.
    let before = if previous == 0 { 0 } else { level(1.0 - rise) };
    let now = level(rise);
    let (select1, intensity1, select2, intensity2) = if now >= before {
        (current.expression, now, previous, before)
    } else {
        (previous, before, current.expression, now)
    };
    let zero_if_neutral = |s: u8, i: u8| if s == 0 { 0 } else { i };
    Some(Expression {
        select1,
        intensity1: zero_if_neutral(select1, intensity1),
        select2,
        intensity2: zero_if_neutral(select2, intensity2),
        init_face: false,
        def: false,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn marks_named_after_expressions_are_expressions() {
        assert_eq!(expression_of_mark("joy"), Some(1));
        assert_eq!(expression_of_mark("Surprise"), Some(6));
        assert_eq!(expression_of_mark("neutral"), Some(0));
        assert_eq!(expression_of_mark("chapter-2"), None);
    }

    #[test]
    fn an_expression_rises_at_its_mark_and_hands_over_to_the_next() {
        let cues = [
            ExpressionCue {
                time_us: 1_000_000,
                expression: 1,
            },
            ExpressionCue {
                time_us: 2_000_000,
                expression: 2,
            },
        ];
        assert_eq!(expression_at(&cues, 999_999), None);
        let start = expression_at(&cues, 1_000_000).unwrap();
        assert_eq!(
            (start.select2, start.intensity1.max(start.intensity2)),
            (0, 0)
        );
        let full = expression_at(&cues, 1_500_000).unwrap();
        assert_eq!((full.select1, full.intensity1), (1, 50));
        let half = expression_at(&cues, 2_150_000).unwrap();
        assert_eq!(half.intensity1 + half.intensity2, 50);
        assert!(
            [half.select1, half.select2].contains(&1) && [half.select1, half.select2].contains(&2)
        );
        let after = expression_at(&cues, 2_400_000).unwrap();
        assert_eq!(
            (after.select1, after.intensity1, after.intensity2),
            (2, 50, 0)
        );
    }
}

//! How a run ended: the [`Outcome`] and the typed [`EndReason`], written to the summary as the
//! strings the telemetry schema fixes (`passed`/`failed`/`aborted`, and the reason's text).

use std::fmt;

use crate::mission::script::ScriptError;
use crate::mission::spec::Outcome;

/// Why a run ended. Its `Display` is the summary's `reason`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum EndReason {
    /// A transition to `done`.
    Done,
    /// The mission time reached the run's limit (s).
    TimeLimit { limit_s: f64 },
    /// The loop stopped without a phase in force.
    Stopped,
    /// A transition to `abort` with the mission's own reason.
    Transition { reason: String },
    /// A hook, a guard or a script target failed; the error names its file:line:col.
    Script(ScriptError),
    /// Reading, commanding or advancing the backend failed.
    Backend { message: String },
    /// The backend read a joint vector of the wrong length.
    BackendJoints { got: usize, expected: usize },
    /// The backend raised a fault (a servo's error, a plant event).
    Fault { message: String },
    /// The estimate could not be updated.
    Estimator { message: String },
    /// The joint input's factorisation did not converge.
    Controller { message: String },
    /// The operator's source asked to stop.
    Operator { reason: String },
    /// A target could not be sampled.
    Target { message: String },
    /// A transition named a phase the mission does not have.
    NoPhase { index: usize },
    /// A model phase whose mode list resolves to no admissible mode.
    NoPhaseCandidates { phase: String },
    /// The controller had no mode to step in.
    NoCandidates,
    /// The transitions switched more phases than the mission has in one cycle.
    TransitionLoop,
    /// The telemetry writer could not write a line it can read back.
    Telemetry { reason: String },
}

impl EndReason {
    /// The outcome this reason ends a run with.
    pub(crate) fn outcome(&self) -> Outcome {
        match self {
            EndReason::Done => Outcome::Passed,
            EndReason::TimeLimit { .. } | EndReason::Stopped => Outcome::Failed,
            _ => Outcome::Aborted,
        }
    }

    /// Whether the backend may no longer answer (its own failure or fault), so that the
    /// default `on_abort` must not move the robot.
    pub(crate) fn backend_lost(&self) -> bool {
        matches!(
            self,
            EndReason::Backend { .. } | EndReason::BackendJoints { .. } | EndReason::Fault { .. }
        )
    }
}

impl fmt::Display for EndReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EndReason::Done => write!(f, "mission done"),
            EndReason::TimeLimit { limit_s } => write!(f, "time limit of {limit_s} s reached"),
            EndReason::Stopped => write!(f, "stopped"),
            EndReason::Transition { reason } => write!(f, "{reason}"),
            EndReason::Script(e) => write!(f, "{e}"),
            EndReason::Backend { message } => write!(f, "backend: {message}"),
            EndReason::BackendJoints { got, expected } => {
                write!(f, "backend reported {got} joints, expected {expected}")
            }
            EndReason::Fault { message } => write!(f, "fault: {message}"),
            EndReason::Estimator { message } => write!(f, "estimator: {message}"),
            EndReason::Controller { message } => write!(f, "controller: {message}"),
            EndReason::Operator { reason } => write!(f, "operator: {reason}"),
            EndReason::Target { message } => write!(f, "target: {message}"),
            EndReason::NoPhase { index } => write!(f, "no phase {index}"),
            EndReason::NoPhaseCandidates { phase } => {
                write!(f, "phase {phase}: no mode candidates")
            }
            EndReason::NoCandidates => write!(f, "no mode candidates"),
            EndReason::TransitionLoop => write!(f, "transitions loop without a control cycle"),
            EndReason::Telemetry { reason } => write!(f, "telemetry: {reason}"),
        }
    }
}

/// The summary's `outcome` string.
pub(crate) fn outcome_str(outcome: Outcome) -> &'static str {
    match outcome {
        Outcome::Passed => "passed",
        Outcome::Failed => "failed",
        Outcome::Aborted => "aborted",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The summary's strings are the telemetry contract (docs/telemetry.md): each reason keeps
    /// its text and outcome.
    #[test]
    fn reasons_keep_their_summary_text_and_outcome() {
        let cases = [
            (EndReason::Done, "passed", "mission done"),
            (
                EndReason::TimeLimit { limit_s: 60.0 },
                "failed",
                "time limit of 60 s reached",
            ),
            (
                EndReason::TimeLimit { limit_s: 0.5 },
                "failed",
                "time limit of 0.5 s reached",
            ),
            (EndReason::Stopped, "failed", "stopped"),
            (
                EndReason::Transition {
                    reason: "door stuck".into(),
                },
                "aborted",
                "door stuck",
            ),
            (
                EndReason::Backend {
                    message: "timeout".into(),
                },
                "aborted",
                "backend: timeout",
            ),
            (
                EndReason::BackendJoints {
                    got: 3,
                    expected: 29,
                },
                "aborted",
                "backend reported 3 joints, expected 29",
            ),
            (
                EndReason::Fault {
                    message: "servo 4".into(),
                },
                "aborted",
                "fault: servo 4",
            ),
            (
                EndReason::Operator {
                    reason: "stop".into(),
                },
                "aborted",
                "operator: stop",
            ),
            (
                EndReason::NoPhaseCandidates {
                    phase: "lift".into(),
                },
                "aborted",
                "phase lift: no mode candidates",
            ),
            (EndReason::NoCandidates, "aborted", "no mode candidates"),
            (
                EndReason::TransitionLoop,
                "aborted",
                "transitions loop without a control cycle",
            ),
        ];
        for (reason, outcome, text) in cases {
            assert_eq!(outcome_str(reason.outcome()), outcome, "{reason:?}");
            assert_eq!(reason.to_string(), text);
        }
    }

    /// Only the backend's own failures keep the default `on_abort` from moving the robot; a
    /// mission's abort reason that happens to begin with "backend" does not.
    #[test]
    fn only_backend_failures_count_as_backend_lost() {
        let lost = [
            EndReason::Backend {
                message: "x".into(),
            },
            EndReason::BackendJoints {
                got: 1,
                expected: 2,
            },
            EndReason::Fault {
                message: "x".into(),
            },
        ];
        assert!(lost.iter().all(EndReason::backend_lost));
        let answering = [
            EndReason::Transition {
                reason: "backend looks odd".into(),
            },
            EndReason::Estimator {
                message: "x".into(),
            },
            EndReason::Controller {
                message: "x".into(),
            },
            EndReason::TimeLimit { limit_s: 1.0 },
            EndReason::TransitionLoop,
        ];
        assert!(!answering.iter().any(EndReason::backend_lost));
    }
}

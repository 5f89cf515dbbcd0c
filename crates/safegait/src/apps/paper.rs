//! The paper's published numbers (Tables II-V), read from the one data file that holds
//! them (`data/paper.toml`, embedded).

use std::collections::BTreeMap;
use std::sync::LazyLock;

use serde::{Deserialize, Serialize};

use crate::baselines::Method;
use crate::model::Task;

/// The paper's numbers for one method and task, where it gives them.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperNumbers {
    /// Table II: largest desired-point position error (m; LC-KMP only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub desired_point_error_max_m: Option<f64>,
    /// Safety column of Table V.
    pub safety: Option<bool>,
    /// Table III: maximal absolute DCM error `[x, y]` at the second step (m).
    pub dcm_max_m: Option<[f64; 2]>,
    /// Table IV: average absolute DCM error `[x, y]` (m).
    pub dcm_mean_m: Option<[f64; 2]>,
    /// Table V: time cost (s), mean and +- spread (MATLAB quadprog).
    pub time_s: Option<[f64; 2]>,
}

/// The data file.
const PAPER_TOML: &str = include_str!("../../data/paper.toml");

type Tables = BTreeMap<String, BTreeMap<String, PaperNumbers>>;

/// The parsed data file (a shipped file: a parse error is a build defect that the tests
/// catch; it reads as "no numbers" rather than a panic).
static PAPER: LazyLock<Tables> = LazyLock::new(|| toml::from_str(PAPER_TOML).unwrap_or_default());

/// The paper's numbers for `method` on `task` (all `None` where it gives none).
pub fn paper_numbers(method: Method, task: Task) -> PaperNumbers {
    PAPER
        .get(task.name())
        .and_then(|t| t.get(method.key()))
        .copied()
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_data_file_parses_and_holds_every_table() {
        let t: Tables = toml::from_str(PAPER_TOML).expect("data/paper.toml");
        assert_eq!(t.len(), 2);
        for task in [Task::Task1, Task::Task2] {
            let lc = paper_numbers(Method::LcKmp, task);
            assert!(lc.desired_point_error_max_m.is_some() && lc.dcm_max_m.is_some());
            assert_eq!(paper_numbers(Method::VanillaLmpc, task).safety, Some(false));
            assert_eq!(paper_numbers(Method::LqrDcm, task), PaperNumbers::default());
        }
        // Table III, LC-KMP, Task 2 (as printed).
        assert_eq!(
            paper_numbers(Method::LcKmp, Task::Task2).dcm_max_m,
            Some([0.0219, 0.0167])
        );
    }
}

//! The paper's claims (Section VII-C) with our verdicts, measured on the comparison.

use std::fmt::Write as _;

use crate::baselines::Method;
use crate::baselines::evaluate::Evaluation;

use super::{Claim, Comparison, Verdict, f4};

const STATEMENT1: &str = "The vanilla LMPC [43] violates zero-step capturability at the second step; LMPC [9], NMPC [44] and LC-KMP obey it (Fig. 11, Table V)";

impl Comparison {
    /// The paper's claims with our verdicts.
    pub fn claims(&self) -> Vec<Claim> {
        let mut out = Vec::new();
        // 1. Vanilla LMPC violates zero-step capturability.
        let c1 = match self.get(Method::VanillaLmpc).and_then(|r| r.evaluation) {
            Some(e) => {
                let s = e.safety;
                Claim {
                    id: "vanilla_violates_zero_step",
                    statement: STATEMENT1,
                    verdict: if s.zero_step_capturable {
                        Verdict::DoesNotHold
                    } else {
                        Verdict::Holds
                    },
                    evidence: if s.zero_step_capturable {
                        format!(
                            "vanilla LMPC keeps the true DCM inside the next foot over the 2nd SS (smallest margin {:.4} m, {} at t = {:.3} s)",
                            s.min_margin_m, s.worst_axis, s.worst_at_s
                        )
                    } else {
                        format!(
                            "vanilla LMPC's true DCM leaves the next foot by {:.4} m ({} at t = {:.3} s)",
                            s.worst_violation_m, s.worst_axis, s.worst_at_s
                        )
                    },
                }
            }
            None => Claim {
                id: "vanilla_violates_zero_step",
                statement: STATEMENT1,
                verdict: Verdict::Undetermined,
                evidence: "the vanilla LMPC failed".into(),
            },
        };
        let mut c1 = c1;
        let others: Vec<String> = [Method::LmpcSafe, Method::NmpcSqp, Method::LcKmp]
            .iter()
            .filter_map(|&m| self.get(m))
            .filter(|r| r.evaluation.is_some() && !r.is_safe())
            .map(|r| r.method.label().to_string())
            .collect();
        if others.is_empty() {
            c1.evidence
                .push_str("; LMPC [9], NMPC [44] and LC-KMP all pass the same check");
        } else {
            let _ = write!(
                c1.evidence,
                "; also violating it: {} (the paper says only the vanilla LMPC does)",
                others.join(", ")
            );
        }
        out.push(c1);

        // 2. LC-KMP has the smallest DCM errors (Tables III, IV: vs LMPC [9] and NMPC [44]).
        let statement2 = "LC-KMP has the smallest maximal and average DCM errors at the second step in both tasks (Tables III, IV; vs LMPC [9] and NMPC [44])";
        let lc = self.get(Method::LcKmp).and_then(|r| r.evaluation);
        let rivals: Vec<(Method, Option<Evaluation>)> = [Method::LmpcSafe, Method::NmpcSqp]
            .iter()
            .map(|&m| (m, self.get(m).and_then(|r| r.evaluation)))
            .collect();
        let c2 = match lc {
            Some(lc) if rivals.iter().all(|(_, e)| e.is_some()) => {
                let mut wins = 0;
                let mut total = 0;
                let mut lost = Vec::new();
                let ours = [
                    lc.dcm_error_second_step_m.max,
                    lc.dcm_error_second_step_m.mean,
                ];
                for (m, e) in &rivals {
                    let Some(e) = e else { continue };
                    let theirs = [
                        e.dcm_error_second_step_m.max,
                        e.dcm_error_second_step_m.mean,
                    ];
                    for (s, stat) in ["max", "mean"].iter().enumerate() {
                        for (a, axis) in ["x", "y"].iter().enumerate() {
                            total += 1;
                            if ours[s][a] < theirs[s][a] {
                                wins += 1;
                            } else {
                                lost.push(format!(
                                    "{stat} {axis}: {} {} <= LC-KMP {}",
                                    m.label(),
                                    f4(theirs[s][a]),
                                    f4(ours[s][a])
                                ));
                            }
                        }
                    }
                }
                let verdict = if wins == total {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                };
                let mut evidence = format!(
                    "LC-KMP smaller in {wins} of {total} comparisons (max x {} y {}, mean x {} y {} m)",
                    f4(ours[0][0]),
                    f4(ours[0][1]),
                    f4(ours[1][0]),
                    f4(ours[1][1])
                );
                if !lost.is_empty() {
                    let _ = write!(evidence, "; not smaller: {}", lost.join("; "));
                }
                if let Some(e) = self.get(Method::LqrDcm).and_then(|r| r.evaluation) {
                    let d = e.dcm_error_second_step_m;
                    let _ = write!(
                        evidence,
                        "; outside the paper's tables, LQR-DCM [30]: max x {} y {}, mean x {} y {} m",
                        f4(d.max[0]),
                        f4(d.max[1]),
                        f4(d.mean[0]),
                        f4(d.mean[1])
                    );
                }
                Claim {
                    id: "lc_kmp_smallest_dcm_errors",
                    statement: statement2,
                    verdict,
                    evidence,
                }
            }
            _ => Claim {
                id: "lc_kmp_smallest_dcm_errors",
                statement: statement2,
                verdict: Verdict::Undetermined,
                evidence: "a method failed".into(),
            },
        };
        out.push(c2);

        // 3. LC-KMP is the cheapest method with safety (Table V).
        let statement3 =
            "LC-KMP is the most efficient generator when safety constraints are included (Table V)";
        let timed_safe = |ms: &[Method]| -> Vec<(Method, f64)> {
            ms.iter()
                .filter_map(|&m| self.get(m))
                .filter(|r| r.is_safe())
                .filter_map(|r| r.timing.map(|t| (r.method, t.median)))
                .collect()
        };
        // The methods of Table V that impose safety constraints (the vanilla LMPC does not,
        // whether or not its trajectory happens to pass the check).
        let table_v = [Method::LmpcSafe, Method::NmpcSqp, Method::LcKmp];
        let c3 = match self.get(Method::LcKmp) {
            Some(r) if r.timing.is_some() && r.is_safe() => {
                let safe_v = timed_safe(&table_v);
                let lc = r.timing.map(|t| t.median).unwrap_or(f64::NAN);
                let faster: Vec<String> = safe_v
                    .iter()
                    .filter(|(m, t)| *m != Method::LcKmp && *t <= lc)
                    .map(|(m, t)| format!("{} {t:.2} ms", m.label()))
                    .collect();
                let list: Vec<String> = safe_v
                    .iter()
                    .map(|(m, t)| format!("{} {t:.2} ms", m.label()))
                    .collect();
                let verdict = if faster.is_empty() {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                };
                let mut evidence = format!(
                    "median time per plan (LC-KMP cold) of the methods that impose safety and pass the check: {}",
                    list.join(", ")
                );
                if !faster.is_empty() {
                    let _ = write!(evidence, "; cheaper than LC-KMP: {}", faster.join(", "));
                }
                if let Some(w) = &self.lc_kmp_warm {
                    let beats: Vec<&str> = safe_v
                        .iter()
                        .filter(|(m, t)| *m != Method::LcKmp && *t <= w.median)
                        .map(|(m, _)| m.label())
                        .collect();
                    let _ = write!(
                        evidence,
                        "; LC-KMP warm-started {:.2} ms ({})",
                        w.median,
                        if beats.is_empty() {
                            "cheaper than every other safe method".to_string()
                        } else {
                            format!("still not cheaper than {}", beats.join(", "))
                        }
                    );
                }
                if let Some(v) = self.get(Method::VanillaLmpc).and_then(|r| r.timing) {
                    let _ = write!(
                        evidence,
                        "; the vanilla LMPC [43] (no safety constraints) takes {:.2} ms",
                        v.median
                    );
                }
                if let Some(l) = self.get(Method::LqrDcm) {
                    match (l.is_safe(), l.timing) {
                        (true, Some(t)) => {
                            let _ = write!(
                                evidence,
                                "; outside Table V, LQR-DCM [30] also passes the zero-step check at {:.2} ms ({}), though it bounds neither the CoP nor the final CoM",
                                t.median,
                                if t.median < lc {
                                    "cheaper than LC-KMP"
                                } else {
                                    "not cheaper than LC-KMP"
                                }
                            );
                        }
                        (false, _) => {
                            let _ = write!(
                                evidence,
                                "; LQR-DCM [30] (outside Table V) fails the zero-step check"
                            );
                        }
                        _ => {}
                    }
                }
                Claim {
                    id: "lc_kmp_cheapest_with_safety",
                    statement: statement3,
                    verdict,
                    evidence,
                }
            }
            Some(r) if r.evaluation.is_some() && !r.is_safe() => Claim {
                id: "lc_kmp_cheapest_with_safety",
                statement: statement3,
                verdict: Verdict::DoesNotHold,
                evidence: "LC-KMP itself fails the safety check".into(),
            },
            _ => Claim {
                id: "lc_kmp_cheapest_with_safety",
                statement: statement3,
                verdict: Verdict::Undetermined,
                evidence: "LC-KMP failed".into(),
            },
        };
        out.push(c3);
        out
    }
}

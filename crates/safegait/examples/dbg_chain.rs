//! Debug (not committed): plan cycle k's tail against cycle k+1's rows.
use safegait::constraints::Constraints;
use safegait::learn::skill::Skill;
use safegait::model::Footholds;
use safegait::plan::{PlanRequest, Planner, PlannerSettings, PlanError};
use safegait::walk::{Overrides, Scenario};
use std::sync::Arc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args().nth(1).unwrap();
    let sc = Scenario::resolve(&path, &Overrides::default())?;
    let fh = &sc.footholds;
    for f in fh { println!("{:?} {:?} {:?} {}", f.index, f.position, f.timing, f.com_height_m); }
    let kmax: usize = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut state = None;
    for k in 0..kmax {
        #[allow(unsafe_code)]
        if k >= 1 { if let Ok(v) = std::env::var("DBGW1") { unsafe { std::env::set_var("DBGW", v); } } }
        let timing = fh[k + 2].timing;
        let robot = timing.apply(&sc.robot);
        let demos = sc.demos.scaled_to(&sc.source_robot, &robot);
        let skill = Arc::new(Skill::learn(&robot, &demos, &robot, &sc.learn, &sc.formulation)?);
        let mut planner = Planner::new(skill.clone(), PlannerSettings::default());
        let fo = Footholds { previous: fh[k].pos(), current: fh[k+1].pos(), next: fh[k+2].pos(), support: fh[k+1].side };
        let mut req = PlanRequest::new(fo).with_com_heights([fh[k].com_height_m, fh[k+1].com_height_m, fh[k+2].com_height_m]);
        if let Some(s) = state { req = req.with_state(s); }
        let plan = match planner.plan(&req) {
            Ok(p) => p,
            Err(PlanError::NotCapturable { error_m, binding, plan }) => { println!("k={k} NOT CAPTURABLE {error_m} {binding:?}"); *plan }
            Err(e) => { println!("k={k} err {e}"); return Ok(()); }
        };
        println!("k={k} active: {:?}", plan.report.active_constraints.iter().map(|l| l.to_string()).collect::<Vec<_>>());
        let tt = robot.step_time_s;
        let s = plan.eval(tt);
        println!("state at T: {:?}", s.as_slice());
        // next plan's rows
        let t2 = fh[k + 3].timing;
        let r2 = t2.apply(&sc.robot);
        let fo2 = Footholds { previous: fh[k+1].pos(), current: fh[k+2].pos(), next: fh[k+3].pos(), support: fh[k+2].side };
        let c2 = Constraints::new(&r2, &fo2, sc.formulation.constraints.clone());
        let td2 = r2.double_support_time_s();
        let mut worst = (0.0f64, String::new());
        let mut t = 0.0;
        let lim: f64 = std::env::var("LIM").ok().and_then(|s| s.parse().ok()).unwrap_or(td2/2.0);
        let mut worst_by: std::collections::BTreeMap<String,(f64,f64)> = Default::default();
        while t <= lim + 1e-9 && tt + t <= 2.0 * tt + 1e-9 {
            let e = plan.eval(tt + t);
            for row in c2.rows(t) {
                let sl = row.slack(&e);
                if sl < worst.0 { worst = (sl, row.label.to_string()); }
                if sl < -1e-9 { let k = format!("{}/{}/{:?}/{:?}/{:?}", row.label.family.name(), row.label.phase.name(), row.label.axis, row.label.bound, row.label.variant); let en = worst_by.entry(k).or_insert((0.0, t)); if sl < en.0 { *en = (sl, t); } }
            }
            t += 0.001;
        }
        for (k2,v) in &worst_by { println!("   {k2} {v:?}"); }
        println!("plan {k} tail vs plan {} ds1 rows: worst slack {:?}", k + 1, worst);
        state = Some(s);
    }
    Ok(())
}

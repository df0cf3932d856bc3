//! The RESO-vs-PID comparison of the paper's Section V with the paper's fixed `b0 = 1`
//! ([`paper`]; `agv dynamics --b0 1 --study`, seed 1). Every upper bound is at most 1.5x the
//! measured value; lower bounds are the thresholds. The payload-adaptive `b0` (the
//! default): `adaptive_reso.rs`.

use std::sync::OnceLock;

use agv_controllers::control::pid::PidGains;
use agv_experiments::command_profile::CommandProfile;
use agv_experiments::harness::run_reso;
use agv_experiments::pid_tuning::{pid_step_on_integrator, pid_step_on_vehicle, Channel, TunedPid};
use agv_experiments::reso_vs_pid::{
    run_case_with_pid, tune_vehicle_pid, Case, CaseReport, ExperimentSettings,
};
use agv_runtime::limits::KinematicLimits;
use agv_runtime::observer::{CommandDerivative, Discretisation, ResoSettings};
use agv_runtime::vehicle::Actuation;
use agv_sim::plant::NoiseSettings;

/// The experiment's settings with the paper's fixed `b0 = 1`.
pub fn paper() -> ExperimentSettings {
    let mut s = ExperimentSettings::default();
    s.reso.adaptation = None;
    s
}

fn tuned() -> &'static [TunedPid; 2] {
    static T: OnceLock<[TunedPid; 2]> = OnceLock::new();
    T.get_or_init(|| tune_vehicle_pid(&paper()).unwrap())
}

fn run(settings: &ExperimentSettings, case: Case) -> CaseReport {
    let t = tuned();
    run_case_with_pid(
        case,
        settings,
        &CommandProfile::mpc_like(),
        [t[0].gains, t[1].gains],
    )
    .unwrap()
}

/// Both cases with the default (paper) settings: Euler observer, held-slope derivative.
fn default_cases() -> &'static [CaseReport; 2] {
    static C: OnceLock<[CaseReport; 2]> = OnceLock::new();
    C.get_or_init(|| {
        let s = paper();
        [run(&s, Case::One), run(&s, Case::Two)]
    })
}

fn variant(disc: Discretisation, deriv: CommandDerivative) -> [CaseReport; 2] {
    let mut s = paper();
    s.reso.discretisation = disc;
    s.reso.command_derivative = deriv;
    [run(&s, Case::One), run(&s, Case::Two)]
}

#[test]
fn the_command_profile_respects_the_papers_limits() {
    let p = CommandProfile::mpc_like();
    assert!(p.within(&KinematicLimits::default(), 1e-12));
    assert_eq!(p.period_s(), 0.05);
    assert!(p.duration_s() >= 35.0);
    // Accelerations, turns both ways, stops.
    let s = p.samples();
    assert!(s.iter().any(|c| c[1] > 0.39) && s.iter().any(|c| c[1] < -0.39));
    assert!(s.windows(2).any(|w| w[0][0] > 0.0 && w[1][0] == 0.0));
}

#[test]
fn case1_figures() {
    let [c1, _] = default_cases();
    // Measured: RESO v 0.00351 (max 0.0305), omega 0.00607 (max 0.0412);
    //           PID  v 0.00772 (max 0.0518), omega 0.01489 (max 0.0843).
    assert!(c1.reso.v.rmse <= 0.0045, "{:?}", c1.reso.v);
    assert!(c1.reso.omega.rmse <= 0.008, "{:?}", c1.reso.omega);
    assert!(c1.reso.v.max <= 0.04 && c1.reso.omega.max <= 0.055);
    assert!(
        c1.pid.v.rmse <= 0.010 && c1.pid.omega.rmse <= 0.020,
        "{:?}",
        c1.pid
    );
}

#[test]
fn case2_figures_and_the_papers_comparison() {
    let [c1, c2] = default_cases();
    // Measured: RESO v 0.00882 (max 0.0540), omega 0.01241 (max 0.0676);
    //           PID  v 0.03098 (max 0.138),  omega 0.05626 (max 0.220).
    assert!(
        c2.reso.v.rmse <= 0.011 && c2.reso.omega.rmse <= 0.016,
        "{:?}",
        c2.reso
    );
    // The PID tuned for the empty vehicle degrades at least 3x (measured 4.01 and 3.78).
    assert!(
        c2.pid.v.rmse >= 3.0 * c1.pid.v.rmse,
        "{:?} vs {:?}",
        c2.pid.v,
        c1.pid.v
    );
    assert!(c2.pid.omega.rmse >= 3.0 * c1.pid.omega.rmse);
    // In case 2 the RESO's RMSE is at most half the PID's (measured 0.285 and 0.221).
    assert!(c2.reso.v.rmse <= 0.40 * c2.pid.v.rmse);
    assert!(c2.reso.omega.rmse <= 0.33 * c2.pid.omega.rmse);
}

/// The issue expects the RESO's case-2 RMSE within 1.5x of case 1. With the paper's
/// parameters at 100 Hz it is not (measured 2.51 for v, 2.04 for omega): in sampled time
/// the loop's inner bandwidth is `L b / (eps b0)` = 33 rad/s empty but 8.3 rad/s loaded
/// (b_v = 1/(M r_w) falls from 0.33 to 0.083 against b0 = 1), so acceleration changes are
/// followed with a 0.12 s lag instead of 0.03 s. This test holds the measured figure.
#[test]
fn reso_payload_sensitivity_with_the_papers_parameters() {
    let [c1, c2] = default_cases();
    let rv = c2.reso.v.rmse / c1.reso.v.rmse;
    let rw = c2.reso.omega.rmse / c1.reso.omega.rmse;
    assert!(rv <= 3.0 && rw <= 2.5, "ratios {rv} {rw}");
    // Still far less sensitive than the PID.
    assert!(rv < 0.7 * c2.pid.v.rmse / c1.pid.v.rmse);
}

/// With the empty vehicle's own gains as b0 (the tightest upper bound of the true gains),
/// the ratios fall to the 1.5 (measured 1.50 and 1.54) and case 2 improves 2x.
#[test]
fn reso_payload_sensitivity_with_b0_at_the_empty_vehicles_gains() {
    let mut s = paper();
    let (b_v, b_w) = s.params.gains(&Default::default());
    s.reso.b0_v = b_v;
    s.reso.b0_omega = b_w;
    let [c1, c2] = [run(&s, Case::One), run(&s, Case::Two)];
    let rv = c2.reso.v.rmse / c1.reso.v.rmse;
    let rw = c2.reso.omega.rmse / c1.reso.omega.rmse;
    assert!(rv <= 1.65 && rw <= 1.7, "ratios {rv} {rw}");
    // Measured case-2 RMSE: v 0.0041, omega 0.0093; RESO / PID 0.13 and 0.17.
    assert!(
        c2.reso.v.rmse <= 0.006 && c2.reso.omega.rmse <= 0.013,
        "{:?}",
        c2.reso
    );
    assert!(c2.reso.v.rmse <= 0.2 * c2.pid.v.rmse);
}

#[test]
fn the_uncertainty_estimate_is_exact_up_to_noise() {
    let [c1, c2] = default_cases();
    // Measured 0.1386 m/s^2 and 0.4307 rad/s^2 in both cases: the deadbeat estimate is the
    // one-step difference, so its error is the noise difference (sqrt 2 sigma / h).
    for c in [c1, c2] {
        assert!(c.reso.d_v.unwrap().rmse <= 0.2, "{:?}", c.reso.d_v);
        assert!(c.reso.d_omega.unwrap().rmse <= 0.6, "{:?}", c.reso.d_omega);
    }
    let s = ExperimentSettings {
        noise: NoiseSettings::default(),
        ..paper()
    };
    let c2 = run(&s, Case::Two);
    // Measured 1.2e-14 and 8.2e-15 without noise.
    assert!(c2.reso.d_v.unwrap().rmse < 1e-9 && c2.reso.d_omega.unwrap().rmse < 1e-9);
}

#[test]
fn euler_against_zoh() {
    let [e1, e2] = default_cases();
    let [z1, z2] = variant(Discretisation::Zoh, CommandDerivative::HeldSlope);
    // Measured ZOH: case 1 v 0.0115, omega 0.0201; case 2 v 0.0149, omega 0.0237; 3.3x and
    // 1.7x worse than Euler in v. Its case ratios (1.29, 1.18) meet the 1.5 only
    // because its case 1 is worse, and its RESO / PID in case 2 is 0.48 and 0.42.
    assert!(
        z1.reso.v.rmse >= 2.0 * e1.reso.v.rmse,
        "{:?} vs {:?}",
        z1.reso.v,
        e1.reso.v
    );
    assert!(z2.reso.v.rmse >= 1.3 * e2.reso.v.rmse);
    assert!(z1.reso.omega.rmse >= 2.0 * e1.reso.omega.rmse);
    assert!(
        z2.reso.v.rmse <= 1.5 * z1.reso.v.rmse && z2.reso.omega.rmse <= 1.5 * z1.reso.omega.rmse
    );
    assert!(z2.reso.v.rmse <= 0.5 * z2.pid.v.rmse && z2.reso.omega.rmse <= 0.5 * z2.pid.omega.rmse);
    assert!(z1.reso.v.rmse <= 0.017 && z2.reso.v.rmse <= 0.022);
}

#[test]
fn the_command_derivative_choice() {
    let [h1, h2] = default_cases();
    let [zero1, zero2] = variant(Discretisation::Euler, CommandDerivative::Zero);
    let [f1, _] = variant(Discretisation::Euler, CommandDerivative::Filtered);
    // Measured case 1 v: held slope 0.00351, filtered 0.00520, zero 0.0208 (a ramp lag of
    // slope / |K|); case 2 v: held 0.00882, zero 0.0232.
    assert!(
        zero1.reso.v.rmse >= 4.0 * h1.reso.v.rmse,
        "{:?}",
        zero1.reso.v
    );
    assert!(zero1.reso.omega.rmse >= 4.0 * h1.reso.omega.rmse);
    assert!(zero2.reso.v.rmse >= 2.0 * h2.reso.v.rmse);
    assert!(f1.reso.v.rmse >= 1.2 * h1.reso.v.rmse && f1.reso.v.rmse <= 0.0075);
    assert!(zero1.reso.v.rmse <= 0.031);
}

#[test]
fn pid_tuning_against_the_papers_gains() {
    let s = paper();
    let [tv, tw] = tuned();
    let paper = PidGains::PAPER;
    // Tuned to the paper's 0.2 s rise time with the paper's shape: overshoot 2.3 %, as the
    // paper's gains give on a unit-gain plant (2.4 %, rise 0.21 s at 100 Hz).
    for t in [tv, tw] {
        assert!((t.response.rise_time_s - 0.2).abs() < 1e-3, "{t:?}");
        assert!(t.response.overshoot <= 0.034, "{t:?}");
    }
    let unit = pid_step_on_integrator(paper, 1.0, 0.01, s.pid_output_max).unwrap();
    assert!((unit.rise_time_s - 0.2).abs() < 0.02, "{unit:?}");
    assert!((unit.overshoot - tv.response.overshoot).abs() < 0.005);
    // On the 30 kg vehicle the paper's gains are 2.5x too slow (measured rise 0.493 s in v,
    // 0.296 s in omega).
    let pv = pid_step_on_vehicle(paper, &s.params, Channel::Linear, 0.01, 10.0).unwrap();
    let pw = pid_step_on_vehicle(paper, &s.params, Channel::Angular, 0.01, 10.0).unwrap();
    assert!(
        pv.rise_time_s >= 2.3 * 0.2 && pv.rise_time_s <= 0.6,
        "{pv:?}"
    );
    assert!(
        pw.rise_time_s >= 1.3 * 0.2 && pw.rise_time_s <= 0.4,
        "{pw:?}"
    );
    // Measured tuned gains: v 3.234 x paper (1 / b_v = 3.0), omega 1.644 x (1 / b_omega = 1.525).
    let sv = tv.gains.k_p / paper.k_p;
    let sw = tw.gains.k_p / paper.k_p;
    assert!(
        (3.1..3.4).contains(&sv) && (1.55..1.75).contains(&sw),
        "scales {sv} {sw}"
    );
    assert_eq!(tv.gains.k_n, paper.k_n);
}

#[test]
fn same_seed_same_figures() {
    let s = paper();
    assert_eq!(run(&s, Case::Two), default_cases()[1]);
    let mut other = s;
    other.noise.seed = 7;
    let c = run(&other, Case::Two);
    assert_ne!(c, default_cases()[1]);
    assert!((c.reso.v.rmse / default_cases()[1].reso.v.rmse - 1.0).abs() < 0.05);
}

#[test]
fn the_reso_drives_dc_motors_by_voltage() {
    // The paper's experiment: eq22 gives motor voltages. M_v = M_omega = 20 V (the torque
    // bounds of 10 are too tight once back-EMF takes 4 V per wheel at 0.4 m/s).
    let s = paper();
    let profile = CommandProfile::mpc_like();
    // Measured RMSE: case 1 v 0.00518, omega 0.00618; case 2 v 0.00903, omega 0.01237.
    for (case, bound_v, bound_w) in [(Case::One, 0.0075, 0.009), (Case::Two, 0.013, 0.018)] {
        let mut plant = case.plant_settings(&s.params, s.noise);
        plant.actuation = Actuation::DcMotor;
        let reso = ResoSettings {
            m_v: 20.0,
            m_omega: 20.0,
            wheel_output_max: s.params.motor.voltage_max_v,
            ..ResoSettings::default()
        };
        let r = run_reso(plant, reso, &profile).unwrap();
        assert!(
            r.v.rmse <= bound_v && r.omega.rmse <= bound_w,
            "{case:?}: {r:?}"
        );
    }
}

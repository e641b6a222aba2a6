//! Exposure formulas against the worked examples of iso.md.

use havsim_iso::IsoError;
use havsim_iso::exposure::*;

fn round1(x: f64) -> f64 {
    (x * 10.0).round() / 10.0
}

fn round2(x: f64) -> f64 {
    (x * 100.0).round() / 100.0
}

#[test]
fn iso_5349_2_annex_e_single_tool() {
    let a8 = partial_exposure(7.4, 2.5);
    assert_eq!(round1(a8), 4.1);
    assert!((a8 - 4.1367).abs() < 1e-3);
    assert!((daily_exposure(&[(7.4, 2.5)]) - a8).abs() < 1e-12);
}

#[test]
fn iso_5349_2_annex_e_forestry() {
    let tools = [(4.6, 2.0), (6.0, 1.0), (3.6, 2.0)];
    let partial: Vec<f64> = tools.iter().map(|&(a, t)| partial_exposure(a, t)).collect();
    assert_eq!(
        partial.iter().map(|&x| round2(x)).collect::<Vec<_>>(),
        [2.30, 2.12, 1.80]
    );
    let a8 = daily_exposure(&tools);
    assert_eq!(round2(a8), 3.61);
    // √(Σ A_i(8)²) is the same thing.
    let alt = partial.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!((a8 - alt).abs() < 1e-12);
    let day = DailyExposure::from_pairs(&tools).unwrap();
    assert!((day.a8() - a8).abs() < 1e-12);
    assert_eq!(day.band(), ExposureBand::EavReached);
    assert!((day.total_duration_h() - 5.0).abs() < 1e-12);
}

#[test]
fn hse_points_and_times() {
    assert!((points(5.0, 3.0) - 150.0).abs() < 1e-9);
    assert!((points(2.5, 8.0) - 100.0).abs() < 1e-9);
    assert!((points(5.0, 8.0) - 400.0).abs() < 1e-9);
    // points = 2·a²·T
    assert!((points(3.7, 1.25) - 2.0 * 3.7 * 3.7 * 1.25).abs() < 1e-9);
    assert!((time_to_eav_h(5.0) - 2.0).abs() < 1e-12);
    assert!((time_to_elv_h(5.0) - 8.0).abs() < 1e-12);
    assert!((time_to_eav_h(2.5) - 8.0).abs() < 1e-12);
    assert!((time_to_elv_h(10.0) - 2.0).abs() < 1e-12);
    // Exposure for exactly the time to the EAV gives A(8) = EAV.
    let a = 7.3;
    assert!((partial_exposure(a, time_to_eav_h(a)) - EAV).abs() < 1e-12);
    assert!((partial_exposure(a, time_to_elv_h(a)) - ELV).abs() < 1e-12);
    assert!(time_to_eav_h(0.0).is_infinite());
    let day = DailyExposure::from_pairs(&[(5.0, 3.0), (2.0, 1.0)]).unwrap();
    assert!((day.points() - 158.0).abs() < 1e-9);
    assert_eq!(
        DailyExposure::from_pairs(&[(10.0, 4.0)]).unwrap().band(),
        ExposureBand::ElvExceeded
    );
    assert_eq!(
        DailyExposure::from_pairs(&[(2.0, 8.0)]).unwrap().band(),
        ExposureBand::BelowEav
    );
}

#[test]
fn vibration_total_value_and_constants() {
    assert!((vibration_total_value(3.0, 4.0, 12.0) - 13.0).abs() < 1e-12);
    assert_eq!((EAV, ELV, T0_H), (2.5, 5.0, 8.0));
}

#[test]
fn annex_c_years_to_blanching() {
    assert!((years_to_blanching(1.0) - 31.8).abs() < 1e-12);
    let d = years_to_blanching(2.5);
    assert!((d - 31.8 * 2.5f64.powf(-1.06)).abs() < 1e-12);
    assert!((d - 12.04).abs() < 0.01, "{d}");
    assert!((years_to_blanching(5.0) - 5.77).abs() < 0.01);
    let day = DailyExposure::from_pairs(&[(5.0, 8.0)]).unwrap();
    assert!((day.years_to_blanching() - years_to_blanching(5.0)).abs() < 1e-12);
}

#[test]
fn parse_durations() {
    let ok = [
        ("2h", 2.0),
        ("45m", 0.75),
        ("45min", 0.75),
        ("1.5h", 1.5),
        ("1h30m", 1.5),
        ("1h 30m", 1.5),
        ("90s", 0.025),
        ("1h30m36s", 1.51),
        (" 2H ", 2.0),
        ("0.5h15m", 0.75),
    ];
    for (s, h) in ok {
        let got = parse_duration_h(s).unwrap_or_else(|e| panic!("{s}: {e}"));
        assert!((got - h).abs() < 1e-12, "{s}: {got}");
    }
    for bad in [
        "",
        "0h",
        "0m0s",
        "-2h",
        "2",
        "h",
        "2x",
        "abc",
        "1m2h",
        "2h2h",
        "1..5h",
        "inf",
        "nan",
        "2 hours ago",
    ] {
        let e = parse_duration_h(bad).expect_err(bad);
        assert!(matches!(e, IsoError::ParseDuration { .. }));
        let msg = e.to_string();
        assert!(
            msg.contains("\"1h30m\"") && msg.contains("\"90s\""),
            "message should list the accepted forms: {msg}"
        );
    }
}

#[test]
fn checked_reports_validate_inputs() {
    assert!(matches!(
        ToolExposure::new("grinder", f64::NAN, 1.0),
        Err(IsoError::Acceleration { .. })
    ));
    assert!(matches!(
        ToolExposure::new("grinder", -1.0, 1.0),
        Err(IsoError::Acceleration { .. })
    ));
    for t in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(matches!(
            ToolExposure::new("grinder", 3.0, t),
            Err(IsoError::Duration { .. })
        ));
    }
    assert!(matches!(
        ToolExposure::new("grinder", 3.0, 25.0),
        Err(IsoError::DayTooLong { .. })
    ));
    let e = DailyExposure::from_pairs(&[(3.0, 20.0), (2.0, 5.0)]).unwrap_err();
    assert!(matches!(e, IsoError::DayTooLong { .. }));
    assert!(e.to_string().contains("24 h"));
    let mut day = DailyExposure::default();
    day.push(ToolExposure::parse("drill", 4.0, "2h").unwrap())
        .unwrap();
    assert!(
        day.push(ToolExposure::new("saw", 4.0, 23.0).unwrap())
            .is_err()
    );
    assert_eq!(day.tools().len(), 1);
    assert!((day.a8() - partial_exposure(4.0, 2.0)).abs() < 1e-12);
    let t = ToolExposure::parse("breaker", 12.0, "30m").unwrap();
    assert!((t.partial_a8() - 3.0).abs() < 1e-12);
    assert!((t.points() - 144.0).abs() < 1e-9);
    let msg = ToolExposure::new("grinder", 3.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("grinder") && msg.contains("> 0"), "{msg}");
}

#[test]
fn regression_exactly_5_is_at_the_limit_not_above() {
    // 5 m/s² for 8 h is A(8) = 5.00: at the limit value, which is exceeded only above it.
    let day = DailyExposure::from_pairs(&[(5.0, 8.0)]).unwrap();
    assert_eq!(day.band(), ExposureBand::AtElv);
    assert!(!elv_exceeded(day.a8()) && eav_reached(day.a8()));
    assert_eq!(ExposureBand::of(5.004), ExposureBand::AtElv);
    assert_eq!(ExposureBand::of(5.006), ExposureBand::ElvExceeded);
    // the action value is reached at exactly 2.5, also through float noise
    let a = 2.5 * 1.3;
    let t = time_to_eav_h(a);
    assert_eq!(
        ExposureBand::of(partial_exposure(a, t)),
        ExposureBand::EavReached
    );
    assert_eq!(ExposureBand::of(2.494), ExposureBand::BelowEav);
    assert_eq!(ExposureBand::ElvExceeded.label(), "ELV exceeded");
}

#[test]
fn regression_day_too_long_message_has_no_long_decimals() {
    let e = DailyExposure::from_pairs(&[(3.0, 20.0), (3.0, 4.0 + 0.1 / 3600.0)]).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("add up to 24 h 0.1 s,"), "{msg}");
    assert_eq!(hours_text(1.5), "1 h 30 min");
    assert_eq!(hours_text(0.0), "0 s");
    assert_eq!(hours_text(25.0), "25 h");
}

#[test]
fn regression_annex_c_years_only_inside_its_range() {
    assert!(years_to_blanching_checked(1.5).is_none());
    assert!(years_to_blanching_checked(25.0).is_none());
    assert!(years_to_blanching_checked(0.0).is_none());
    let d = years_to_blanching_checked(2.5).unwrap();
    assert!((d - 12.04).abs() < 0.01, "{d}");
    assert!(years_to_blanching_checked(BLANCHING_A8_RANGE.0).is_some());
    assert!(years_to_blanching_checked(BLANCHING_A8_RANGE.1).is_some());
}

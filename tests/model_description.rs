//! The committed `modelDescription/*.xml` must be exactly what the Rust variable tables generate,
//! so the XML, the value references and the start values cannot drift apart.

use artery_cosim::fmi2::{Causality, VarType, xml::model_description};
use artery_cosim::fmus::all_model_infos;

#[test]
fn committed_model_descriptions_match_the_rust_tables() {
    for info in all_model_infos() {
        let path = format!("{}/modelDescription/{}.xml", env!("CARGO_MANIFEST_DIR"), info.model_identifier);
        let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {path}: {e}"));
        assert!(
            committed == model_description(&info),
            "{path} is out of date with the Rust variable table: run `cargo run --bin gen-model-description`"
        );
    }
}

#[test]
fn value_references_are_unique_per_type_and_names_unique() {
    for info in all_model_infos() {
        let mut seen = std::collections::HashSet::new();
        let mut names = std::collections::HashSet::new();
        for v in &info.variables {
            assert!(seen.insert((v.var_type(), v.value_reference)), "{}: duplicate vr {}", info.model_identifier, v.value_reference);
            assert!(names.insert(v.name), "{}: duplicate name {}", info.model_identifier, v.name);
            if v.causality == Causality::Output {
                assert!(!v.has_start, "{}: output {} must not carry a start value", info.model_identifier, v.name);
            }
            if let Some(u) = v.unit {
                assert!(artery_cosim::fmi2::units::unit(u).is_some(), "{}: unit {u} not defined", v.name);
            }
            if v.var_type() == VarType::Real && v.causality == Causality::Parameter {
                assert!(v.unit.is_some(), "{}: Real parameter {} has no unit", info.model_identifier, v.name);
            }
        }
    }
}

#[test]
fn default_experiments_cover_ten_beats_at_a_step_each_unit_is_accurate_at() {
    // (Network1D: 30 periods of its network's inflow)
    use artery_cosim::artery::ArteryParams;
    use artery_cosim::circulation::CirculationParams;
    let beat = CirculationParams::default().t_c;
    for info in all_model_infos() {
        let de = &info.default_experiment;
        if info.model_identifier == "Network1D" {
            // the network's own case: 30 periods of its inflow (the default network is periodic
            // after about 20) at its time step
            let spec: artery_cosim::network::NetworkSpec = serde_json::from_str(artery_cosim::fmus::network1d::NETWORK_JSON).unwrap();
            let period = spec.inflow.period().unwrap();
            assert_eq!((de.start_time, de.stop_time, de.step_size), (0.0, 30.0 * period, spec.dt));
            continue;
        }
        assert_eq!((de.start_time, de.stop_time), (0.0, 10.0 * beat), "{}: 10 beats of {beat} s", info.model_identifier);
        let step = match info.model_identifier {
            // the segment: its internal step dt_max, the paper's coupling step (docs/fmus.md)
            "Artery1D" => ArteryParams::default().dt_max,
            // the lumped models sub-step (RK4 at dt_max with located valve switches) or integrate
            // exactly: a 1 ms output step loses nothing alone
            _ => 1e-3,
        };
        assert_eq!(de.step_size, step, "{}", info.model_identifier);
    }
}

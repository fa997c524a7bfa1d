//! The paper's experiments as files: `configs/world.toml` is the default world (the
//! simulator's fields and the built-in scenarios), so an experiment is a file, not code.

use aerotrack_sim::{Scenario, SimConfig};
use serde::Deserialize;

fn repo_file(name: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../configs")
        .join(name);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn world_toml_is_the_default_world() {
    let text = repo_file("world.toml");
    let mut table: toml::Table = text.parse().unwrap();
    table.remove("scenario");
    let cfg =
        SimConfig::from_toml_str(&toml::to_string(&table).unwrap(), "configs/world.toml").unwrap();
    assert_eq!(
        cfg.get(),
        &SimConfig::default(),
        "configs/world.toml and SimConfig::default() disagree; the default is:\n{}",
        toml::to_string(&SimConfig::default()).unwrap()
    );
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Scenarios {
    scenario: Vec<Scenario>,
}

#[test]
fn world_toml_lists_the_builtin_scenarios() {
    let mut table: toml::Table = repo_file("world.toml").parse().unwrap();
    let mut only = toml::Table::new();
    only.insert("scenario".into(), table.remove("scenario").unwrap());
    let file: Scenarios = only.try_into().unwrap();
    let names: Vec<&str> = file.scenario.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, Scenario::builtin_names());
    for s in &file.scenario {
        assert_eq!(s, &Scenario::builtin(&s.name).unwrap(), "{}", s.name);
    }
}

#[test]
fn world_toml_is_the_paper_world_and_its_hash_does_not_depend_on_formatting() {
    use aerotrack_sim::World;
    let file = World::from_toml_str(&repo_file("world.toml"), "configs/world.toml").unwrap();
    let paper = aerotrack_sim::World::paper();
    assert_eq!(file, paper);
    assert!(file.is_paper());
    // the canonical text reads back to the same world and hash
    let again = World::from_toml_str(&paper.to_toml(), "canonical").unwrap();
    assert_eq!(again.hash(), paper.hash());
    assert_eq!(paper.hash().len(), 16);
    // a changed value changes the hash; listing a built-in scenario unchanged does not
    let k10 = World::from_toml_str("[camera]\nk = 10.0\n", "k10").unwrap();
    assert_ne!(k10.hash(), paper.hash());
    let listed = World::from_toml_str(
        "[[scenario]]\nname = \"vibration\"\nvibration_sigma_deg = 0.1\n\
         [scenario.motion]\nkind = \"rectilinear\"\n[scenario.disturbance]\nkind = \"none\"\n",
        "listed",
    )
    .unwrap();
    assert_eq!(listed.hash(), paper.hash());
}

#[test]
fn a_world_file_overrides_and_adds_scenarios_and_names_bad_fields() {
    use aerotrack_sim::World;
    let w = World::from_toml_str(
        "[[scenario]]\nname = \"vibration\"\nvibration_sigma_deg = 0.3\n\
         [scenario.motion]\nkind = \"rectilinear\"\n[scenario.disturbance]\nkind = \"none\"\n\
         [[scenario]]\nname = \"shaky-random\"\nvibration_sigma_deg = 0.2\n\
         [scenario.motion]\nkind = \"random\"\n[scenario.disturbance]\nkind = \"none\"\n",
        "w",
    )
    .unwrap();
    assert_eq!(
        w.config("vibration").unwrap().get().vibration.sigma_deg,
        0.3
    );
    assert_eq!(w.scenario_names().last(), Some(&"shaky-random"));
    assert_eq!(w.scenario_names().len(), 9);
    let check = |text: &str, want: &str| {
        let e = World::from_toml_str(text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{e}");
    };
    check("[camera]\nzoom = 3\n", "zoom");
    check("dt_s = -1.0\n", "dt_s must be in");
    check("[[scenario]]\nname = \"x\"\n", "[[scenario]]");
    check("not toml", "bad.toml");
    assert!(World::from_toml_str("", "empty").unwrap().is_paper());
    assert!(
        World::paper()
            .config("nowhere")
            .unwrap_err()
            .to_string()
            .starts_with("unknown scenario 'nowhere'; expected one of rectilinear, s-curve")
    );
    // serde round trip (the form checkpoints and configs embed)
    let json = serde_json::to_string(&w).unwrap();
    let back: World = serde_json::from_str(&json).unwrap();
    assert_eq!(back, w);
}

#[test]
fn a_held_out_cut_changes_only_its_scenario_and_the_hash() {
    let paper = aerotrack_sim::World::paper();
    let cut = aerotrack_sim::SignalCut {
        start_step: 250,
        end_step: 310,
    };
    let w = paper
        .with_signal_cut(aerotrack_sim::ROBUSTNESS_SCENARIO, Some(cut))
        .unwrap();
    assert_ne!(w.hash(), paper.hash());
    for s in paper.scenarios() {
        let other = w.scenario(&s.name).unwrap();
        if s.name == aerotrack_sim::ROBUSTNESS_SCENARIO {
            assert_eq!(other.signal_cut, Some(cut));
            assert_eq!(other.motion, s.motion);
        } else {
            assert_eq!(other, s);
        }
    }
    // the same cut back gives the same world, bit for bit
    let back = w
        .with_signal_cut(aerotrack_sim::ROBUSTNESS_SCENARIO, s_cut(&paper))
        .unwrap();
    assert_eq!(back.hash(), paper.hash());
    assert!(paper.with_signal_cut("nowhere", None).is_err());
}

fn s_cut(w: &aerotrack_sim::World) -> Option<aerotrack_sim::SignalCut> {
    w.scenario(aerotrack_sim::ROBUSTNESS_SCENARIO)
        .unwrap()
        .signal_cut
}

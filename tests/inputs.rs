//! Malformed section tables and configs: each gives an error that names the
//! row and column, or the config key.

use evroute::config::Config;
use evroute::track::{Finish, SectionTable, TableForm};

const FINISH: Finish = Finish {
    x_m: 5275.0,
    z_m: 359.0,
};

fn parse(text: &str) -> Result<evroute::track::table::ReadTable, String> {
    SectionTable::parse(text, "t.csv".as_ref(), FINISH).map_err(|e| e.to_string())
}

const HEAD: &str = "id,x_ini_m,x_final_m,z_ini_m,z_final_m,radius_m,mu_x,mu_y,v_posted_kmh\n";

#[test]
fn canonical_round_trip() {
    let text = format!("{HEAD}1,0,100,10,12,,,,\n2,100,150.5,12,12.5,-40,1.1,1.2,80\n");
    let read = parse(&text).unwrap();
    assert_eq!(read.form, TableForm::Canonical);
    assert!(read.warnings.is_empty());
    let t = &read.table;
    assert_eq!(t.sections.len(), 2);
    assert_eq!(t.sections[1].radius_m, Some(-40.0));
    assert_eq!(t.sections[1].mu_y, Some(1.2));
    assert_eq!(t.sections[0].radius_m, None);
    let again = parse(&t.to_canonical_csv()).unwrap().table;
    assert_eq!(&again, t);
}

#[test]
fn appendix_form_reads_and_closes_at_finish() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/appendix_a.csv");
    let read = SectionTable::read(path.as_ref(), FINISH).unwrap();
    assert_eq!(read.form, TableForm::AppendixA);
    let t = &read.table;
    assert_eq!(t.sections.len(), 107);
    assert_eq!(t.sections[74].id, 75);
    assert!((t.sections[74].length_m() - 4.215).abs() < 1e-9);
    assert_eq!(t.sections[106].x_final_m, 5275.0);
    assert_eq!(t.sections[106].z_final_m, 359.0);
    assert_eq!(t.sections[0].radius_m, None);
    // Appendix form round trip.
    let again = parse(&t.to_appendix_csv()).unwrap().table;
    assert_eq!(&again, t);
}

#[test]
fn gap_overlap_and_lengths_name_the_row() {
    let gap = parse(&format!("{HEAD}1,0,100,0,0,,,,\n2,101,150,0,0,,,,\n")).unwrap_err();
    assert!(
        gap.contains("row 3") && gap.contains("x_ini_m") && gap.contains("gap"),
        "{gap}"
    );
    let overlap = parse(&format!("{HEAD}1,0,100,0,0,,,,\n2,99,150,0,0,,,,\n")).unwrap_err();
    assert!(
        overlap.contains("row 3") && overlap.contains("overlap"),
        "{overlap}"
    );
    let zero = parse(&format!("{HEAD}1,0,100,0,0,,,,\n2,100,100,0,0,,,,\n")).unwrap_err();
    assert!(
        zero.contains("row 3") && zero.contains("length 0"),
        "{zero}"
    );
    let negative = parse(&format!("{HEAD}1,0,-5,0,0,,,,\n")).unwrap_err();
    assert!(
        negative.contains("row 2") && negative.contains("x_final_m"),
        "{negative}"
    );
    // Appendix form: x_ini not increasing.
    let back = parse("id,x_ini_m,radius_m,z_m\n1,0,inf,0\n2,50,inf,1\n3,40,inf,2\n").unwrap_err();
    assert!(back.contains("row 3"), "{back}");
}

#[test]
fn nan_radius_zero_and_bad_numbers_name_row_and_column() {
    let nan = parse(&format!("{HEAD}1,0,100,NaN,0,,,,\n")).unwrap_err();
    assert!(
        nan.contains("row 2") && nan.contains("z_ini_m") && nan.contains("NaN"),
        "{nan}"
    );
    let zero = parse(&format!("{HEAD}1,0,100,0,0,0,,,\n")).unwrap_err();
    assert!(
        zero.contains("row 2") && zero.contains("radius_m") && zero.contains("radius 0"),
        "{zero}"
    );
    let word = parse(&format!("{HEAD}1,0,abc,0,0,,,,\n")).unwrap_err();
    assert!(
        word.contains("row 2") && word.contains("x_final_m") && word.contains("`abc`"),
        "{word}"
    );
    let mu = parse(&format!("{HEAD}1,0,100,0,0,,-1,,\n")).unwrap_err();
    assert!(mu.contains("mu_x"), "{mu}");
    let ragged = parse(&format!("{HEAD}1,0,100,0\n")).unwrap_err();
    assert!(
        ragged.contains("row 2") || ragged.contains("line 2"),
        "{ragged}"
    );
}

#[test]
fn missing_or_misspelled_columns_are_named() {
    let missing = parse("id,x_ini_m,x_final_m,z_ini_m,radius_m\n1,0,1,0,\n").unwrap_err();
    assert!(
        missing.contains("z_final_m") && missing.contains("row 1"),
        "{missing}"
    );
    let typo = parse("id,x_ini_m,x_finall_m,z_ini_m,z_final_m,radius_m\n1,0,1,0,0,\n").unwrap_err();
    assert!(
        typo.contains("x_final_m") && typo.contains("x_finall_m"),
        "{typo}"
    );
    let appendix_typo = parse("id,x_ini,radius_m,z_m\n1,0,inf,0\n").unwrap_err();
    assert!(
        appendix_typo.contains("x_ini_m") && appendix_typo.contains("`x_ini`"),
        "{appendix_typo}"
    );
}

#[test]
fn extra_columns_are_ignored_with_a_warning() {
    let read = parse("id,x_ini_m,radius_m,z_m,comment\n1,0,inf,0,start\n2,10,50,1,bend\n").unwrap();
    assert_eq!(read.table.sections.len(), 2);
    assert_eq!(read.warnings.len(), 1);
    assert!(read.warnings[0].contains("comment"));
}

#[test]
fn empty_and_duplicate_tables_are_errors() {
    assert!(parse(HEAD).unwrap_err().contains("no rows"));
    assert!(parse("").is_err());
    let dup = parse(&format!("{HEAD}1,0,100,0,0,,,,\n1,100,200,0,0,,,,\n")).unwrap_err();
    assert!(dup.contains("id 1 appears twice"), "{dup}");
}

#[test]
fn finish_before_last_start_names_the_key() {
    let err = SectionTable::parse(
        "id,x_ini_m,radius_m,z_m\n1,0,inf,0\n2,50,inf,1\n",
        "t.csv".as_ref(),
        Finish {
            x_m: 40.0,
            z_m: 0.0,
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("track.finish_m"), "{err}");
}

fn config(text: &str, sets: &[&str]) -> Result<Config, String> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    Config::from_toml_str(text, "p.toml".as_ref(), &sets).map_err(|e| e.to_string())
}

#[test]
fn pipeline_toml_lists_every_key_with_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/pipeline.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let file: Config = config(&text, &[]).unwrap();
    let mut default = Config::default();
    default.project.name = file.project.name.clone();
    assert_eq!(
        file, default,
        "pipeline.toml and Config::default() disagree"
    );
    // Every key of the schema appears in the file.
    let known = toml::Value::try_from(Config::default()).unwrap();
    let parsed: toml::Value = toml::from_str(&text).unwrap();
    fn walk(k: &toml::Value, p: &toml::Value, prefix: &str) {
        if let (Some(kt), Some(pt)) = (k.as_table(), p.as_table()) {
            for (key, val) in kt {
                let dotted = format!("{prefix}{key}");
                let sub = pt
                    .get(key)
                    .unwrap_or_else(|| panic!("pipeline.toml lacks `{dotted}`"));
                walk(val, sub, &format!("{dotted}."));
            }
        }
    }
    walk(&known, &parsed, "");
}

#[test]
fn unknown_keys_are_named_with_a_hint() {
    let err = config("[vehicle]\nmasss_kg = 400\n", &[]).unwrap_err();
    assert!(
        err.contains("vehicle.masss_kg") && err.contains("did you mean `mass_kg`"),
        "{err}"
    );
    let err = config("[vehicel]\nmass_kg = 400\n", &[]).unwrap_err();
    assert!(err.contains("vehicel") && err.contains("vehicle"), "{err}");
    let err = config("", &["powertrain.gear=3"]).unwrap_err();
    assert!(err.contains("powertrain.gear"), "{err}");
}

#[test]
fn out_of_range_values_are_named() {
    for (set, key) in [
        ("battery.mass_kg=-1", "battery.mass_kg"),
        ("vehicle.mass_factor=0.9", "vehicle.mass_factor"),
        (
            "powertrain.motor_efficiency=1.2",
            "powertrain.motor_efficiency",
        ),
        ("track.mu_x=0", "track.mu_x"),
        (
            "vehicle.cg_to_front_axle_m=3.0",
            "vehicle.cg_to_front_axle_m",
        ),
        ("vehicle.cg_height_m=2.0", "vehicle.cg_height_m"),
        (
            "simulation.quadrature_panels=0",
            "simulation.quadrature_panels",
        ),
        (
            "powertrain.power_map_pij=[1.0, 2.0]",
            "powertrain.power_map_pij",
        ),
        (
            "optimization.variables={\"battery.mass_kg\" = [10, 5]}",
            "optimization.variables",
        ),
        ("driving.reference_time_s=nan", "driving.reference_time_s"),
    ] {
        let err = config("", &[set]).unwrap_err();
        assert!(err.contains(key), "{set}: {err}");
    }
}

#[test]
fn wrong_kinds_and_bad_overrides_are_explained() {
    let err = config("", &["vehicle.mass_kg=\"heavy\""]).unwrap_err();
    assert!(
        err.contains("vehicle.mass_kg") && err.contains("expected a number"),
        "{err}"
    );
    let err = config("", &["vehicle.drive=awd"]).unwrap_err();
    assert!(err.contains("awd") && err.contains("rear"), "{err}");
    let err = config("", &["justakey"]).unwrap_err();
    assert!(err.contains("key=value"), "{err}");
    let err = config("[vehicle\n", &[]).unwrap_err();
    assert!(err.contains("p.toml"), "{err}");
}

#[test]
fn overrides_take_effect_and_integers_become_floats() {
    let c = config(
        "",
        &[
            "vehicle.cg_height_m=0.3",
            "battery.mass_kg=40",
            "vehicle.drive=front",
        ],
    )
    .unwrap();
    assert_eq!(c.vehicle.cg_height_m, 0.3);
    assert_eq!(c.battery.mass_kg, 40.0);
    assert_eq!(c.vehicle.drive, evroute::config::Drive::Front);
    let c = config("", &["track.v_posted_kmh=inf"]).unwrap();
    assert!(c.track.v_posted_kmh.is_infinite());
}

#[test]
fn section_ranges_are_read_and_checked() {
    let ok = config(
        "[[sections.ranges]]\nfrom_m = 0.0\nto_m = 800.0\nmu_x = 1.1\n",
        &["sections.ranges=[{from_m=0.0,to_m=100.0,v_posted_kmh=50.0},{from_m=200.0,to_m=300.0,mu_y=0.9}]"],
    )
    .unwrap();
    assert_eq!(ok.sections.ranges.len(), 2);
    assert_eq!(ok.sections.ranges[1].mu_y, Some(0.9));
    let err = config("[[sections.ranges]]\nfrom_m = 100.0\nto_m = 50.0\n", &[]).unwrap_err();
    assert!(err.contains("sections.ranges[0].to_m"), "{err}");
    let err = config(
        "[[sections.ranges]]\nfrom_m = 0.0\nto_m = 50.0\nmu_x = -1.0\n",
        &[],
    )
    .unwrap_err();
    assert!(err.contains("sections.ranges[0].mu_x"), "{err}");
    let err = config(
        "[[sections.ranges]]\nfrom_m = 0.0\nto_m = 50.0\nmux = 1.0\n",
        &[],
    )
    .unwrap_err();
    assert!(err.contains("mux"), "{err}");
}

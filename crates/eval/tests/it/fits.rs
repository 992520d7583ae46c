//! A model that cannot see every pedestrian of a setting is refused before any trial runs,
//! with an error naming the file, the rows it reads and the pedestrians the setting has.

use std::path::Path;

use eval::Choice;
use eval::Setting;

#[test]
fn a_model_that_cannot_see_every_pedestrian_is_refused() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = crowdnav::EnvConfig::paper();
    for model in ["group_aware", "socialnce"] {
        let path = root.join(format!("models/{model}.safetensors"));
        let choice = Choice::parse(&format!("learned={}", path.display()), &cfg).unwrap();
        let twelve = Setting {
            grouping: crowdnav::Grouping::Single,
            n_humans: 12,
        };
        let Err(err) = eval::evaluate(
            &cfg,
            std::slice::from_ref(&choice),
            &[twelve],
            1,
            0,
            "x",
            false,
            &|_| {},
        ) else {
            panic!("12 pedestrians for a 10-row model were accepted");
        };
        let err = err.to_string();
        assert!(
            err.contains(&format!("{model}.safetensors"))
                && err.contains("reads 10")
                && err.contains("12 pedestrians")
                && err.contains("single/12"),
            "{err}"
        );
        // Ten fit.
        let ten = Setting {
            n_humans: 10,
            ..twelve
        };
        assert!(eval::evaluate(&cfg, &[choice], &[ten], 1, 0, "x", false, &|_| {}).is_ok());
    }
}

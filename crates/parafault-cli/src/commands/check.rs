//! `parafault check MODEL`: validates a model and prints its legs, joints and limits
//! (the text of [`parafault_io::report::check`]).

use anyhow::Result;
use parafault_io::report::check::{self, Home};

use crate::cli::CheckArgs;
use crate::input::{bad, load_robot};

/// Runs the check.
pub fn run(a: &CheckArgs) -> Result<()> {
    let model = load_robot(&a.model)?;
    let config = match model.home_configuration() {
        None => None,
        Some(Ok(c)) => Some(c),
        Some(Err(e)) => {
            // the model part first, as before the home pose was solved
            crate::output::print(&check::model(&model));
            return Err(bad(format!(
                "{}: key `home_pose`: {e}; give a pose that every leg reaches",
                model.source()
            )));
        }
    };
    let text = match &config {
        None => check::table(&model, None),
        Some(config) => {
            let joint_parameter = config
                .q
                .iter()
                .enumerate()
                .map(|(i, q)| model.joint_parameter(i, q.as_slice()))
                .collect::<Result<Vec<_>, _>>()?;
            let inspection = model.inspect_modes(config, None, 0, &[])?;
            check::table(
                &model,
                Some(&Home {
                    config,
                    joint_parameter: &joint_parameter,
                    inspection: &inspection,
                }),
            )
        }
    };
    crate::output::print(&text);
    Ok(())
}

//! Prints each controller's colour of the figures as JSON
//! (`{"fxafc-g": "#d62728", ...}`): `scripts/web` gives it to the page, so
//! the page's colours are the figures' and Python's.

use mecanum_sim::ControllerId;

fn main() {
    let entries: Vec<String> = ControllerId::ALL
        .into_iter()
        .map(|id| {
            format!(
                "{:?}: {:?}",
                id.name(),
                mecanum_plot::figures::controller_hex(id)
            )
        })
        .collect();
    println!("{{{}}}", entries.join(", "));
}

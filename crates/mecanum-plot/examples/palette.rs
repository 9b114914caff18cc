//! Prints the figures' colours as JSON: each controller's
//! (`{"controllers": {"fxafc-g": "#d62728", ...}`) and the four wheels'
//! (`"wheels": ["#17becf", ...]}`). `scripts/web` gives it to the page, so
//! the page's colours are the figures' and Python's.

use mecanum_sim::ControllerId;

fn main() {
    let controllers: Vec<String> = ControllerId::ALL
        .into_iter()
        .map(|id| {
            format!(
                "{:?}: {:?}",
                id.name(),
                mecanum_plot::figures::controller_hex(id)
            )
        })
        .collect();
    let wheels: Vec<String> = (0..4)
        .map(|w| format!("{:?}", mecanum_plot::figures::wheel_hex(w)))
        .collect();
    println!(
        "{{\"controllers\": {{{}}}, \"wheels\": [{}]}}",
        controllers.join(", "),
        wheels.join(", ")
    );
}

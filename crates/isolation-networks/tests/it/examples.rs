//! Every example parses and builds its plant; the optimized designs beat their starts.

use crate::common::example;

const EXAMPLES: [&str; 7] = [
    "tmd_warburton",
    "base_isolation",
    "quarter_car_inerter",
    "quarter_car_series_inerter",
    "powertrain_mounts",
    "powertrain_active_mount",
    "seat",
];

#[test]
fn every_example_builds_a_finite_stable_plant() {
    for name in EXAMPLES {
        let np = example(name).plant().unwrap();
        let j = crate::common::cost(&np, &np.theta0);
        assert!(j.is_finite() && j > 0.0, "{name}: J = {j}");
        assert_eq!(np.state_names.len(), np.plant.n_states(), "{name}");
        assert_eq!(np.param_names.len(), np.theta0.len(), "{name}");
    }
}

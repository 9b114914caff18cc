// test_tracking_controller.cpp: the ros2_control-shaped class on its own,
// against the simulator's plant through the C ABI (no ROS installed).
//
// Usage: test_tracking_controller SCENARIO.toml
//
// Checks, each printed as "ok" or "FAILED" (the exit status is the number
// of failures):
//  1. 30 s of scenario A at 1 kHz through update(): the torques written to
//     the command interfaces equal, bit for bit, those of a controller
//     stepped directly through mecanum_controller_step;
//  2. the tracking error after 10 s is below 1e-4 m (RMS);
//  3. a missing scenario file fails on_configure with the file named;
//  4. a non-finite measurement makes update() return ERROR, name the
//     problem and command zero torque;
//  5. a controller configured from MecanumParameters tracks a reference
//     given with set_reference().
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include "mecanum_tracking_controller.hpp"

using namespace mecanum_ros2;

static int failures = 0;
static void check(bool ok, const char *what) {
    std::printf("%s: %s\n", ok ? "ok" : "FAILED", what);
    if (!ok) ++failures;
}

int main(int argc, char **argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s SCENARIO.toml\n", argv[0]);
        return 2;
    }
    // The hardware: the simulator's plant, and the memory behind the interfaces.
    double state[10] = {0}, command[4] = {0};
    std::vector<LoanedStateInterface> state_interfaces;
    std::vector<LoanedCommandInterface> command_interfaces;
    auto names = MecanumTrackingController::state_interface_names();
    for (std::size_t i = 0; i < names.size(); ++i) state_interfaces.push_back({names[i], &state[i]});
    auto commands = MecanumTrackingController::command_interface_names();
    for (std::size_t i = 0; i < commands.size(); ++i) command_interfaces.push_back({commands[i], &command[i]});

    MecanumTrackingController controller;
    check(controller.on_configure(argv[1], "fxafc-g") == CallbackReturn::SUCCESS, "on_configure from the scenario");
    check(controller.on_activate(state_interfaces, command_interfaces) == CallbackReturn::SUCCESS, "on_activate");

    // The same controller stepped directly, for comparison.
    char message[512] = "";
    MecanumScenario *scenario = nullptr;
    mecanum_scenario_load(argv[1], nullptr, &scenario, message, sizeof message);
    MecanumController *direct = nullptr;
    mecanum_controller_from_scenario(scenario, "fxafc-g", &direct, message, sizeof message);
    MecanumPlant *plant = nullptr;
    mecanum_plant_from_scenario(scenario, &plant);
    mecanum_scenario_destroy(scenario);

    const double period = controller.period();
    const long substeps = std::lround(period / mecanum_plant_dt(plant));
    const uint64_t steps = mecanum_plant_steps(plant);
    bool identical = true, all_ok = true;
    double squared = 0.0;
    long scored = 0;
    for (uint64_t k = 0;; ++k) {
        const double t = mecanum_plant_time(plant);
        if (k % (uint64_t)substeps == 0) {
            mecanum_plant_measure(plant, state, state + 3);
            all_ok &= controller.update(Time{t}, Duration{period}) == return_type::OK;
            double torque[4];
            mecanum_controller_step(direct, t, period, state, state + 3, k == 0 ? nullptr : state + 6, nullptr, torque);
            identical &= std::memcmp(torque, command, sizeof torque) == 0;
            // The drives apply the command: what the effort state interfaces report next.
            for (int w = 0; w < 4; ++w) state[6 + w] = command[w];
            if (t >= 10.0) {
                auto out = controller.output();
                squared += out->error[0] * out->error[0] + out->error[1] * out->error[1];
                ++scored;
            }
        }
        if (k == steps) break;
        mecanum_plant_step(plant, command);
    }
    check(all_ok, "every update() returned OK");
    check(identical, "update() wrote the torques of a direct mecanum_controller_step, bit for bit");
    const double rms = std::sqrt(squared / scored);
    std::printf("   RMS position error after 10 s: %.3e m\n", rms);
    check(rms < 1e-4, "tracking error after 10 s below 1e-4 m");
    mecanum_plant_destroy(plant);
    mecanum_controller_destroy(direct);

    MecanumTrackingController missing;
    const bool refused = missing.on_configure("no-such-scenario.toml", "fxafc-g") == CallbackReturn::FAILURE;
    check(refused && missing.error().find("no-such-scenario.toml") != std::string::npos,
          ("a missing scenario fails on_configure: " + missing.error()).c_str());

    state[0] = NAN;
    command[0] = 1.0;
    const bool stopped = controller.update(Time{30.001}, Duration{period}) == return_type::ERROR;
    check(stopped && controller.error().find("not finite") != std::string::npos && command[0] == 0.0,
          ("a NaN pose: update() returns ERROR and commands zero: " + controller.error()).c_str());

    MecanumParameters parameters;
    mecanum_parameters_paper(MECANUM_CONTROLLER_STSMC, &parameters);
    MecanumTrackingController stsmc;
    check(stsmc.on_configure(parameters) == CallbackReturn::SUCCESS, "on_configure from MecanumParameters (STSMC)");
    double state2[10] = {0}, command2[4] = {0};
    std::vector<LoanedStateInterface> s2;
    std::vector<LoanedCommandInterface> c2;
    for (std::size_t i = 0; i < names.size(); ++i) s2.push_back({names[i], &state2[i]});
    for (std::size_t i = 0; i < commands.size(); ++i) c2.push_back({commands[i], &command2[i]});
    stsmc.on_activate(s2, c2);
    MecanumReference target = {{0.5, 0.0, 0.0}, {0, 0, 0}, {0, 0, 0}};
    stsmc.set_reference(target);
    stsmc.update(Time{0.0}, Duration{1e-3});
    check(command2[0] != 0.0 && stsmc.output()->error[0] == -0.5,
          "a reference from set_reference(): error -0.5 m on x, a non-zero torque");
    return failures;
}

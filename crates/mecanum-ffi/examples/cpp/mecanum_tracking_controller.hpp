// mecanum_tracking_controller.hpp: a mecanum controller in the shape of a
// ros2_control controller (controller_interface::ControllerInterface),
// without ROS: the lifecycle callbacks, the loaned state and command
// interfaces and update(time, period) are stand-ins with ros2_control's
// names, so the class drops into a real controller plugin by replacing
// the stand-ins with the ROS types (see the comments marked ROS).
//
// Where the data goes, once per control period:
//
//   state interfaces   base/x, base/y, base/theta (pose, world frame)
//                      base/vx, base/vy, base/omega (world velocity)
//                      wheel_<i>/effort (the torque each drive applied; optional)
//        |
//        v
//   update(time, period) -> mecanum_controller_step
//        |
//        v
//   command interfaces wheel_<i>/effort (N m, saturated at the limit)
//
// The controller itself is the C ABI's (mecanum.h); the class owns the
// handle (RAII), never allocates in update(), and is not thread-safe (as
// ros2_control calls update() from one thread).
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "mecanum.h"

namespace mecanum_ros2 {

// ---- stand-ins for the ros2_control / rclcpp types (ROS: use the real ones)
enum class return_type { OK, ERROR };         // controller_interface::return_type
enum class CallbackReturn { SUCCESS, FAILURE, ERROR };  // rclcpp_lifecycle ... CallbackReturn
struct Time { double t; double seconds() const { return t; } };          // rclcpp::Time
struct Duration { double dt; double seconds() const { return dt; } };    // rclcpp::Duration
struct LoanedStateInterface {                 // hardware_interface::LoanedStateInterface
    std::string name;
    const double *value;
    double get_value() const { return *value; }
};
struct LoanedCommandInterface {               // hardware_interface::LoanedCommandInterface
    std::string name;
    double *value;
    void set_value(double v) { *value = v; }
};
// ----

class MecanumTrackingController {
public:
    // The interfaces this controller claims, in the order it reads them
    // (ROS: state_interface_configuration(), command_interface_configuration()).
    static std::vector<std::string> state_interface_names() {
        return {"base/x", "base/y", "base/theta", "base/vx", "base/vy", "base/omega",
                "wheel_1/effort", "wheel_2/effort", "wheel_3/effort", "wheel_4/effort"};
    }
    static std::vector<std::string> command_interface_names() {
        return {"wheel_1/effort", "wheel_2/effort", "wheel_3/effort", "wheel_4/effort"};
    }

    // on_configure: the scenario file and the controller's name (ROS: two
    // parameters of the node, e.g. "scenario" and "controller").
    CallbackReturn on_configure(const std::string &scenario_path, const std::string &controller) {
        char message[512] = "";
        MecanumScenario *scenario = nullptr;
        if (mecanum_scenario_load(scenario_path.c_str(), nullptr, &scenario, message, sizeof message) !=
            MECANUM_STATUS_OK) {
            error_ = message;
            return CallbackReturn::FAILURE;
        }
        MecanumController *handle = nullptr;
        const MecanumStatus status =
            mecanum_controller_from_scenario(scenario, controller.c_str(), &handle, message, sizeof message);
        mecanum_scenario_destroy(scenario);
        if (status != MECANUM_STATUS_OK) {
            error_ = message;
            return CallbackReturn::FAILURE;
        }
        controller_.reset(handle);
        return CallbackReturn::SUCCESS;
    }

    // on_configure from plain parameters (no scenario file: the firmware way).
    CallbackReturn on_configure(const MecanumParameters &parameters) {
        char message[512] = "";
        MecanumController *handle = nullptr;
        if (mecanum_controller_new(&parameters, &handle, message, sizeof message) != MECANUM_STATUS_OK) {
            error_ = message;
            return CallbackReturn::FAILURE;
        }
        controller_.reset(handle);
        return CallbackReturn::SUCCESS;
    }

    // on_activate: the loaned interfaces, in the configured order. The next
    // update() initialises the observer at the measured state.
    CallbackReturn on_activate(std::vector<LoanedStateInterface> state,
                               std::vector<LoanedCommandInterface> command) {
        if (!controller_ || state.size() != state_interface_names().size() ||
            command.size() != command_interface_names().size()) {
            error_ = "on_activate: configure first, and loan every claimed interface";
            return CallbackReturn::ERROR;
        }
        state_ = std::move(state);
        command_ = std::move(command);
        mecanum_controller_reset(controller_.get());
        first_ = true;
        return CallbackReturn::SUCCESS;
    }

    // The reference at the next update, e.g. from a trajectory topic's
    // callback (ROS: a realtime buffer); without one, the scenario's.
    void set_reference(const MecanumReference &reference) { reference_ = reference; }

    // update: read the state interfaces, step, write the command interfaces.
    return_type update(const Time &time, const Duration &period) {
        double pose[3], velocity[3], applied[4];
        for (int i = 0; i < 3; ++i) {
            pose[i] = state_[i].get_value();
            velocity[i] = state_[3 + i].get_value();
        }
        for (int w = 0; w < 4; ++w) applied[w] = state_[6 + w].get_value();
        double torque[4];
        const MecanumStatus status = mecanum_controller_step(
            controller_.get(), time.seconds(), period.seconds(), pose, velocity,
            first_ ? nullptr : applied, reference_ ? &*reference_ : nullptr, torque);
        if (status != MECANUM_STATUS_OK) {
            char message[256] = "";
            mecanum_controller_last_error(controller_.get(), message, sizeof message);
            error_ = message;
            for (auto &c : command_) c.set_value(0.0);  // a safe command: no torque
            return return_type::ERROR;
        }
        for (int w = 0; w < 4; ++w) command_[w].set_value(torque[w]);
        first_ = false;
        return return_type::OK;
    }

    // What the last update computed (observer estimate, funnel, error).
    std::optional<MecanumOutput> output() const {
        MecanumOutput out;
        if (!controller_ || mecanum_controller_output(controller_.get(), &out) != MECANUM_STATUS_OK)
            return std::nullopt;
        return out;
    }

    double period() const { return mecanum_controller_period(controller_.get()); }
    const std::string &error() const { return error_; }

private:
    struct Destroy {
        void operator()(MecanumController *c) const { mecanum_controller_destroy(c); }
    };
    std::unique_ptr<MecanumController, Destroy> controller_;
    std::vector<LoanedStateInterface> state_;
    std::vector<LoanedCommandInterface> command_;
    std::optional<MecanumReference> reference_;
    std::string error_;
    bool first_ = true;
};

}  // namespace mecanum_ros2

// `swarmloc dxl-sim`: simulated XL430-W250-T servos on a pseudo-terminal. Prints the pty path
// (open it with `swarmloc dxl --port PATH ...` or any Dynamixel software) and serves until
// Ctrl-C, so the real termios code path is exercised without hardware.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>

#include "cli.hpp"
#include "signals.hpp"
#include "swarmloc/dynamixel/control_table.hpp"
#include "swarmloc/dynamixel/sim/sim_bus.hpp"
#include "swarmloc/dynamixel/sim/sim_server.hpp"
#include "swarmloc/hal/clock.hpp"
#include "swarmloc/hal/linux/serial_port.hpp"

namespace swarmloc::app {

void register_dxl_sim(CLI::App& root) {
  struct Opts {
    std::vector<int> ids{1};
    std::uint32_t baud = 57600;
    int return_delay_us = 500;
    double duration_s = 0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* app = root.add_subcommand("dxl-sim", "simulated XL430 servos on a pseudo-terminal");
  app->add_option("--ids", o->ids, "servo IDs, e.g. 1,2")
      ->delimiter(',')
      ->check(CLI::Range(0, 252))
      ->capture_default_str();
  app->add_option("--baud", o->baud, "the servos' baud rate (sets the wire-time model)")
      ->capture_default_str();
  app->add_option("--return-delay-us", o->return_delay_us,
                  "Return Delay Time of every servo (0..508 us)")
      ->check(CLI::Range(0, 508))
      ->capture_default_str();
  app->add_option("--duration", o->duration_s, "stop after this many seconds (0 = until Ctrl-C)")
      ->check(non_negative("s"));
  app->add_flag("--json", o->json, "print {\"port\": PATH} instead of text");
  app->callback([o] {
    const auto code = dxl::code_from_baud(o->baud);
    if (!code) {
      print_error(o->json, "dxl-sim", "usage",
                  "--baud " + std::to_string(o->baud) +
                      " is not an XL430 rate (9600, 57600, 115200, 1M, 2M, 3M, 4M, 4.5M)");
      exit_with(kExitUsage);
    }
    dxl::sim::SimBus bus;
    for (int id : o->ids) {
      auto& s = bus.add(static_cast<std::uint8_t>(id));
      s.poke(dxl::reg::baud_rate.address, 1, *code);
      s.poke(dxl::reg::return_delay_time.address, 1,
             static_cast<std::uint32_t>(o->return_delay_us / 2));
    }
    auto pty = hal::sys::open_pty_master();
    if (!pty) {
      print_error(o->json, "dxl-sim", pty.error());
      exit_with(kExitNoDevice);
    }
    if (o->json)
      print_json(nlohmann::json{{"port", pty->slave_path}}, true);
    else
      std::cout << pty->slave_path << std::endl;
    std::cout.flush();
    if (!o->json)
      std::cerr << "swarmloc dxl-sim: " << o->ids.size() << " XL430 at " << o->baud
                << " baud; try: swarmloc dxl --port " << pty->slave_path << " --baud " << o->baud
                << " scan\n";
    auto& stop = stop_on_signals();
    std::thread timer;
    std::atomic<bool> done{false};
    if (o->duration_s > 0)
      timer = std::thread([&] {
        const auto until =
            std::chrono::steady_clock::now() + std::chrono::duration<double>(o->duration_s);
        while (!done && std::chrono::steady_clock::now() < until)
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        stop = true;
      });
    dxl::sim::SimServer server(bus, *pty->master, hal::SystemClock::instance());
    // Servos answer only a host at their Baud Rate (address 8), so a wrong --baud is silence,
    // as with real ones (docs/bringup-dynamixel.md, "wrong baud").
    server.set_line_baud(pty->slave_baud);
    auto st = server.serve(stop);
    done = true;
    if (timer.joinable()) timer.join();
    if (!st) {
      print_error(o->json, "dxl-sim", st.error());
      exit_with(kExitFailure);
    }
  });
}

}  // namespace swarmloc::app

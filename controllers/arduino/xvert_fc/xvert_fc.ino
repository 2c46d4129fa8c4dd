// xvert_fc: the X-Vert flight controller firmware for HITL, Arduino Nano 33
// IoT (ATSAMD21G18A, Cortex-M0+) + WIZnet W5500 Ethernet (SPI).
//
// The same portable code as the simulator's SIL loop and fc_emulator:
// xvert::ctrl::FlightController (estimators (34)-(37), velocity law
// (49)-(50), BNC / NDI / INDI, mixer) behind the FC-link protocol
// (xvert/link/protocol.hpp, drivers/PROTOCOL.md). Per UDP datagram:
//   parsePacket -> DecodeDownlink -> xvert::fc::Exchange (FlightController::Step
//   and the reply's fields) -> EncodeUplink -> reply to the sender.
// A datagram that does not decode is dropped, counted by reason, and not
// answered. The first valid frame of a new run_id resets the estimators and
// laws (Reset(q_hover, sonar_m)). fc_proc_ns is micros() from parsePacket()
// returning to just before the reply is handed to the W5500.
//
// HITL: the servo and ESC outputs are NOT driven. The commands only travel
// back to the simulator; the elevons and propellers of the vehicle on the
// bench stay still. XVERT_DRIVE_OUTPUTS (below) shows where the Servo writes
// go for flight, which also needs the LSM6DS3 and HC-SR04 drivers in place of
// the downlink: not part of this sketch.
//
// Build: README.md beside this file (../prepare_sketch.sh lays out src/ and
// generates src/xvert_fc_params.hpp; then arduino-cli compile --fqbn
// arduino:samd:nano_33_iot with -std=gnu++20).

#include <SPI.h>
#include <Ethernet.h>
#include <EthernetUdp.h>

// ============================ RIG CONFIGURATION ============================
// Edit these for your rig (config/rig.yaml on the host side must agree).

// The FC's own address: static, so that the FC never waits for a DHCP server.
static byte kFcMac[6] = {0x02, 0x58, 0x56, 0x46, 0x43, 0x01};  // locally administered
static const IPAddress kFcIp(192, 168, 50, 2);
static const IPAddress kFcDns(192, 168, 50, 1);
static const IPAddress kFcGateway(192, 168, 50, 1);
static const IPAddress kFcSubnet(255, 255, 255, 0);
static const uint16_t kFcPort = 47801;  // xvert::link::kDefaultFcPort

// The HIL server: downlinks from any other address are ignored (counted).
static const IPAddress kServerIp(192, 168, 50, 1);
static const bool kAcceptAnySource = false;

static const int kW5500CsPin = 10;  // W5500 chip select on the SPI bus

// One status line per second on the USB serial port (only while a terminal
// is open; the loop never waits for the port).
static const bool kSerialStatus = true;
static const unsigned long kSerialBaud = 115200;

// Flight outputs (only with XVERT_DRIVE_OUTPUTS = 1; pins and pulse widths
// to be calibrated on the vehicle).
static const int kServoRightPin = 5;
static const int kServoLeftPin = 6;
static const int kEscRightPin = 9;
static const int kEscLeftPin = 3;
static const float kServoCentreUs = 1500.0f;  // elevon at 0 rad
static const float kServoUsPerRad = 700.0f;   // elevon pulse slope
static const float kEscMinUs = 1000.0f;       // tau = 0
static const float kEscMaxUs = 2000.0f;       // tau = 1
// ===========================================================================

// 0 (default, HITL): the servos and ESCs are not driven.
// 1 (flight): the actuator commands are written to the servos and ESCs.
#ifndef XVERT_DRIVE_OUTPUTS
#define XVERT_DRIVE_OUTPUTS 0
#endif

// 1: boot_id from the ATECC608A crypto chip's hardware random number
// generator (ArduinoECCX08 library); 0 (default): ADC noise mixed with
// micros() and the SAMD21's serial number (no extra library).
#ifndef XVERT_BOOT_ID_ECCX08
#define XVERT_BOOT_ID_ECCX08 0
#endif

#if XVERT_DRIVE_OUTPUTS
#include <Servo.h>
#warning "XVERT_DRIVE_OUTPUTS=1: the servos and ESCs follow the commands. Remove the propellers for any bench test."
#endif
#if XVERT_BOOT_ID_ECCX08
#include <ArduinoECCX08.h>
#endif

// Arduino.h defines min, max, abs, round, constrain and sq as function-like
// macros, which can rewrite declarations in the C++ standard headers that
// the portable code pulls in (std::numeric_limits<T>::min(), std::round(),
// ...) depending on the core and compiler versions. Nothing below uses them.
#undef min
#undef max
#undef abs
#undef round
#undef constrain
#undef sq

// The portable code, copied into src/ by prepare_sketch.sh.
#include "src/xvert_fc_params.hpp"
#include "src/xvert/ctrl/flight_controller.hpp"
#include "src/xvert/link/protocol.hpp"
#include "src/xvert/fc/exchange.hpp"

namespace ctrl = xvert::ctrl;
namespace xfc = xvert::fc;
namespace xlink = xvert::link;

// Firmware state: one struct, no other mutable globals.
struct FcState {
  ctrl::FlightController fc;
  EthernetUDP udp;
  const char* config_error = nullptr;
  xfc::ExchangeState exchange; // boot_id, loop_counter (replies since boot), the run
  // Counters (the serial status line).
  uint32_t datagrams = 0;
  uint32_t rejected_source = 0;
  uint32_t drops[xlink::kDecodeErrorCount] = {};
  uint32_t last_proc_us = 0;
  uint32_t max_proc_us = 0;
  unsigned long last_status_ms = 0;
  // Datagram buffers: one byte more than the largest message, so an
  // oversized datagram is seen as such.
  uint8_t rx[xlink::kMaxMessageSize + 1];
  uint8_t tx[xlink::kUplinkSize];
#if XVERT_DRIVE_OUTPUTS
  Servo servo_right, servo_left, esc_right, esc_left;
#endif
};
static FcState g;

// 32-bit mix (the MurmurHash3 finaliser): spreads a few noisy bits over the word.
static uint32_t Mix32(uint32_t h) {
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  return h;
}

// A random, non-zero boot_id, different at every power-on.
static uint32_t MakeBootId() {
#if XVERT_BOOT_ID_ECCX08
  if (ECCX08.begin()) {
    uint32_t id = 0;
    while (id == 0) id = static_cast<uint32_t>(ECCX08.random(0x7FFFFFFFL)) ^ (micros() << 1);
    return id;
  }
#endif
  // The SAMD21 serial number (128 bits at fixed addresses: tells boards
  // apart), then the low bits of 64 ADC conversions of a floating input and
  // the micros() at which each ends (tell boots apart).
  static const uint32_t* const kSerial[4] = {
      reinterpret_cast<const uint32_t*>(0x0080A00Cu), reinterpret_cast<const uint32_t*>(0x0080A040u),
      reinterpret_cast<const uint32_t*>(0x0080A044u), reinterpret_cast<const uint32_t*>(0x0080A048u)};
  uint32_t h = 0x811C9DC5u;
  for (int i = 0; i < 4; ++i) h = Mix32(h ^ *kSerial[i]);
  for (int i = 0; i < 64; ++i) {
    const uint32_t a = static_cast<uint32_t>(analogRead(A7));
    h = Mix32(h ^ (a & 0x0Fu) ^ (micros() << 4));
  }
  return h != 0 ? h : 0x58564643u;
}

#if XVERT_DRIVE_OUTPUTS
// Flight: the actuator commands (already within their limits) as pulses.
static void WriteOutputs(const ctrl::Actuators& a) {
  g.servo_right.writeMicroseconds(static_cast<int>(kServoCentreUs + kServoUsPerRad * a.delta_right_rad));
  g.servo_left.writeMicroseconds(static_cast<int>(kServoCentreUs + kServoUsPerRad * a.delta_left_rad));
  g.esc_right.writeMicroseconds(static_cast<int>(kEscMinUs + (kEscMaxUs - kEscMinUs) * a.tau_right));
  g.esc_left.writeMicroseconds(static_cast<int>(kEscMinUs + (kEscMaxUs - kEscMinUs) * a.tau_left));
}
#endif

static void PrintStatus() {
  if (!kSerialStatus || !Serial) return;
  uint32_t dropped = 0;
  for (uint32_t d : g.drops) dropped += d;
  Serial.print("xvert_fc: boot_id 0x");
  Serial.print(g.exchange.boot_id, HEX);
  Serial.print(", datagrams ");
  Serial.print(g.datagrams);
  Serial.print(", replies ");
  Serial.print(g.exchange.loop_counter);
  Serial.print(", dropped ");
  Serial.print(dropped);
  Serial.print(", rejected source ");
  Serial.print(g.rejected_source);
  Serial.print(", proc last ");
  Serial.print(g.last_proc_us);
  Serial.print(" us max ");
  Serial.print(g.max_proc_us);
  Serial.print(" us");
  if (Ethernet.hardwareStatus() == EthernetNoHardware) Serial.print(", NO W5500 FOUND (check kW5500CsPin)");
  else if (Ethernet.linkStatus() == LinkOFF) Serial.print(", Ethernet link down");
  Serial.println();
  for (size_t i = 1; i < xlink::kDecodeErrorCount; ++i) {
    if (g.drops[i] == 0) continue;
    Serial.print("  dropped ");
    Serial.print(xlink::ToString(static_cast<xlink::DecodeError>(i)));
    Serial.print(": ");
    Serial.println(g.drops[i]);
  }
}

void setup() {
  if (kSerialStatus) Serial.begin(kSerialBaud);

  g.config_error = g.fc.Configure(xvert::fc_params::kFlightControllerParams);

  Ethernet.init(kW5500CsPin);
  Ethernet.begin(kFcMac, kFcIp, kFcDns, kFcGateway, kFcSubnet);
  g.udp.begin(kFcPort);

  xfc::Boot(g.fc, g.exchange, MakeBootId());

#if XVERT_DRIVE_OUTPUTS
  g.servo_right.attach(kServoRightPin);
  g.servo_left.attach(kServoLeftPin);
  g.esc_right.attach(kEscRightPin);
  g.esc_left.attach(kEscLeftPin);
  g.esc_right.writeMicroseconds(static_cast<int>(kEscMinUs));  // motors off until the first command
  g.esc_left.writeMicroseconds(static_cast<int>(kEscMinUs));
#endif
}

void loop() {
  if (g.config_error != nullptr) {
    // Parameters refused: never answer (the server sees a dead FC), say why.
    if (kSerialStatus && Serial && millis() - g.last_status_ms >= 1000) {
      g.last_status_ms = millis();
      Serial.print("xvert_fc: Configure() rejects parameter ");
      Serial.println(g.config_error);
    }
    return;
  }
  if (millis() - g.last_status_ms >= 1000) {
    g.last_status_ms = millis();
    PrintStatus();
  }

  const int size = g.udp.parsePacket();
  if (size <= 0) return;
  const uint32_t t_rx_us = micros();
  const IPAddress from_ip = g.udp.remoteIP();
  const uint16_t from_port = g.udp.remotePort();
  if (!kAcceptAnySource && !(from_ip == kServerIp)) {
    ++g.rejected_source;  // its bytes are discarded by the next parsePacket()
    return;
  }
  ++g.datagrams;

  // 1. Decode (an oversized datagram is refused without being read whole).
  const int n = g.udp.read(g.rx, sizeof g.rx);
  xlink::Downlink d;
  const xlink::DecodeError e = size > static_cast<int>(sizeof g.rx) ? xlink::DecodeError::kTooLong
                               : n < 0 ? xlink::DecodeError::kTooShort
                                       : xlink::DecodeDownlink(g.rx, static_cast<size_t>(n), &d);
  if (e != xlink::DecodeError::kOk) {
    ++g.drops[static_cast<size_t>(e)];
    return;
  }

  // 2.-3. A new run starts from rest; one control period; the reply's fields
  // (xvert/fc/exchange.hpp, shared with every FC of the rig).
  xlink::Uplink u;
  [[maybe_unused]] const xfc::ExchangeResult res = xfc::Exchange(g.fc, g.exchange, d, &u);

#if XVERT_DRIVE_OUTPUTS
  WriteOutputs(res.out.actuators);
#endif

  // 4. The reply.
  // micros() wraps every 71.6 min; the unsigned difference does not care.
  uint32_t proc_us = micros() - t_rx_us;
  if (proc_us == 0) proc_us = 1;  // 0 would read as "not measured"
  u.fc_proc_ns = proc_us < 4294967u ? proc_us * 1000u : 0xFFFFFFFFu;
  const size_t len = xlink::EncodeUplink(u, g.tx, sizeof g.tx);
  g.udp.beginPacket(from_ip, from_port);
  g.udp.write(g.tx, len);
  g.udp.endPacket();

  g.last_proc_us = proc_us;
  if (proc_us > g.max_proc_us) g.max_proc_us = proc_us;
}

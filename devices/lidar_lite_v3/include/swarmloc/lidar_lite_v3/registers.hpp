// LIDAR-Lite v3 register map (Garmin "LIDAR-Lite v3 Operation Manual and Technical
// Specifications", register table). Bit fields sit
// beside their register.
#pragma once

#include <cstdint>

namespace swarmloc::lidar::reg {

inline constexpr std::uint8_t kDefaultAddress = 0x62;

inline constexpr std::uint8_t ACQ_COMMAND = 0x00;
inline constexpr std::uint8_t kCmdReset = 0x00;               // reload all defaults, incl. the address
inline constexpr std::uint8_t kCmdMeasureNoCorrection = 0x03;
inline constexpr std::uint8_t kCmdMeasureWithCorrection = 0x04;  // with receiver bias correction

inline constexpr std::uint8_t STATUS = 0x01;
inline constexpr std::uint8_t kStatusBusy = 1U << 0;
inline constexpr std::uint8_t kStatusReferenceOverflow = 1U << 1;
inline constexpr std::uint8_t kStatusSignalOverflow = 1U << 2;
inline constexpr std::uint8_t kStatusInvalidSignal = 1U << 3;  // 1 = peak not detected
inline constexpr std::uint8_t kStatusSecondaryReturn = 1U << 4;
inline constexpr std::uint8_t kStatusHealth = 1U << 5;         // 1 = reference and receiver bias ok
inline constexpr std::uint8_t kStatusProcessError = 1U << 6;

inline constexpr std::uint8_t SIG_COUNT_VAL = 0x02;  // maximum acquisition count, default 0x80
inline constexpr std::uint8_t ACQ_CONFIG_REG = 0x04;  // default 0x08
inline constexpr std::uint8_t kAcqDisableReference = 1U << 6;
inline constexpr std::uint8_t kAcqUseMeasureDelay = 1U << 5;
inline constexpr std::uint8_t kAcqDisableReferenceFilter = 1U << 4;
inline constexpr std::uint8_t kAcqQuickTerminationDisabled = 1U << 3;  // 0 = quick termination on
inline constexpr std::uint8_t kAcqUseRefCount = 1U << 2;
inline constexpr std::uint8_t kAcqModePinMask = 0x03;

inline constexpr std::uint8_t VELOCITY = 0x09;         // signed cm, current - previous
inline constexpr std::uint8_t PEAK_CORR = 0x0c;
inline constexpr std::uint8_t NOISE_PEAK = 0x0d;
inline constexpr std::uint8_t SIGNAL_STRENGTH = 0x0e;
inline constexpr std::uint8_t FULL_DELAY_HIGH = 0x0f;  // distance, cm, high byte
inline constexpr std::uint8_t FULL_DELAY_LOW = 0x10;
inline constexpr std::uint8_t OUTER_LOOP_COUNT = 0x11;
inline constexpr std::uint8_t REF_COUNT_VAL = 0x12;
inline constexpr std::uint8_t LAST_DELAY_HIGH = 0x14;
inline constexpr std::uint8_t LAST_DELAY_LOW = 0x15;
inline constexpr std::uint8_t UNIT_ID_HIGH = 0x16;     // serial number
inline constexpr std::uint8_t UNIT_ID_LOW = 0x17;
inline constexpr std::uint8_t I2C_ID_HIGH = 0x18;      // write the serial here to unlock 0x1a
inline constexpr std::uint8_t I2C_ID_LOW = 0x19;
inline constexpr std::uint8_t I2C_SEC_ADDR = 0x1a;     // new 7-bit address (even values only)
inline constexpr std::uint8_t THRESHOLD_BYPASS = 0x1c;
inline constexpr std::uint8_t I2C_CONFIG = 0x1e;
inline constexpr std::uint8_t kI2cConfigDisableDefault = 1U << 3;  // answer only the new address
inline constexpr std::uint8_t COMMAND = 0x40;
inline constexpr std::uint8_t HARDWARE_VERSION = 0x41;  // undocumented for v3 (PX4, ArduPilot read it)
inline constexpr std::uint8_t MEASURE_DELAY = 0x45;
inline constexpr std::uint8_t SOFTWARE_VERSION = 0x4f;  // undocumented for v3
inline constexpr std::uint8_t POWER_CONTROL = 0x65;

// Bit 7 of the register pointer requests auto-increment for multi-byte reads; the distance
// is read as two bytes from 0x8f, high byte first.
inline constexpr std::uint8_t kAutoIncrement = 0x80;

}  // namespace swarmloc::lidar::reg

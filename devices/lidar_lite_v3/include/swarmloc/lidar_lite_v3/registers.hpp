// LIDAR-Lite v3 register map: Garmin "LIDAR-Lite v3 Operation Manual and Technical
// Specifications" (Rev. 0A, 09/2016): its "Control Register List" and "Detailed Control
// Register Definitions". One style: every register and every value is kName; the comment
// gives the manual's register name, so the table and this file can be read side by side.
// Bit fields sit beside their register.
#pragma once

#include <cstdint>

namespace swarmloc::lidar::reg {

// The factory address (8-bit 0xc4 write / 0xc5 read).
inline constexpr std::uint8_t kDefaultAddress = 0x62;

inline constexpr std::uint8_t kAcqCommand = 0x00;  // ACQ_COMMAND (write only)
inline constexpr std::uint8_t kCmdReset = 0x00;    // all defaults, incl. the address
inline constexpr std::uint8_t kCmdMeasureNoCorrection = 0x03;
inline constexpr std::uint8_t kCmdMeasureWithCorrection = 0x04;  // with receiver bias correction

inline constexpr std::uint8_t kStatus = 0x01;  // STATUS (read only)
inline constexpr std::uint8_t kStatusBusy = 1U << 0;
inline constexpr std::uint8_t kStatusReferenceOverflow = 1U << 1;
inline constexpr std::uint8_t kStatusSignalOverflow = 1U << 2;
inline constexpr std::uint8_t kStatusInvalidSignal = 1U << 3;  // 1 = peak not detected
inline constexpr std::uint8_t kStatusSecondaryReturn = 1U << 4;
inline constexpr std::uint8_t kStatusHealth = 1U << 5;  // 1 = reference and receiver bias ok
inline constexpr std::uint8_t kStatusProcessError = 1U << 6;

inline constexpr std::uint8_t kSigCountVal = 0x02;   // SIG_COUNT_VAL: max acq. count, default 0x80
inline constexpr std::uint8_t kAcqConfigReg = 0x04;  // ACQ_CONFIG_REG, default 0x08
inline constexpr std::uint8_t kAcqDisableReference = 1U << 6;
inline constexpr std::uint8_t kAcqUseMeasureDelay = 1U << 5;
inline constexpr std::uint8_t kAcqDisableReferenceFilter = 1U << 4;
inline constexpr std::uint8_t kAcqQuickTerminationDisabled = 1U << 3;  // 0 = quick termination on
inline constexpr std::uint8_t kAcqUseRefCount = 1U << 2;
inline constexpr std::uint8_t kAcqModePinMask = 0x03;

inline constexpr std::uint8_t kVelocity = 0x09;        // VELOCITY: signed cm, current - previous
inline constexpr std::uint8_t kPeakCorr = 0x0c;        // PEAK_CORR
inline constexpr std::uint8_t kNoisePeak = 0x0d;       // NOISE_PEAK
inline constexpr std::uint8_t kSignalStrength = 0x0e;  // SIGNAL_STRENGTH
inline constexpr std::uint8_t kFullDelayHigh = 0x0f;   // FULL_DELAY_HIGH: distance, cm, high byte
inline constexpr std::uint8_t kFullDelayLow = 0x10;    // FULL_DELAY_LOW
inline constexpr std::uint8_t kOuterLoopCount = 0x11;  // OUTER_LOOP_COUNT
inline constexpr std::uint8_t kRefCountVal = 0x12;     // REF_COUNT_VAL
inline constexpr std::uint8_t kLastDelayHigh = 0x14;   // LAST_DELAY_HIGH
inline constexpr std::uint8_t kLastDelayLow = 0x15;    // LAST_DELAY_LOW
inline constexpr std::uint8_t kUnitIdHigh = 0x16;      // UNIT_ID_HIGH: serial number
inline constexpr std::uint8_t kUnitIdLow = 0x17;       // UNIT_ID_LOW
inline constexpr std::uint8_t kI2cIdHigh = 0x18;       // I2C_ID_HIGH: the serial here unlocks 0x1a
inline constexpr std::uint8_t kI2cIdLow = 0x19;        // I2C_ID_LOW
inline constexpr std::uint8_t kI2cSecAddr = 0x1a;      // I2C_SEC_ADDR: new 7-bit address, even only
inline constexpr std::uint8_t kThresholdBypass = 0x1c;             // THRESHOLD_BYPASS
inline constexpr std::uint8_t kI2cConfig = 0x1e;                   // I2C_CONFIG
inline constexpr std::uint8_t kI2cConfigDisableDefault = 1U << 3;  // answer only the new address
inline constexpr std::uint8_t kCommand = 0x40;                     // COMMAND (test mode)
// 0x41 and 0x4f are not in the v3 register list; PX4's ll40ls and ArduPilot read them.
inline constexpr std::uint8_t kHardwareVersion = 0x41;
inline constexpr std::uint8_t kMeasureDelay = 0x45;  // MEASURE_DELAY
inline constexpr std::uint8_t kSoftwareVersion = 0x4f;
inline constexpr std::uint8_t kPowerControl = 0x65;  // POWER_CONTROL

// Manual, I2C protocol description: bit 7 of the register pointer requests auto-increment for
// multi-byte access; the distance is read as two bytes from 0x8f, high byte first.
inline constexpr std::uint8_t kAutoIncrement = 0x80;
[[nodiscard]] constexpr std::uint8_t auto_increment(std::uint8_t r) {
  return static_cast<std::uint8_t>(r | kAutoIncrement);
}

}  // namespace swarmloc::lidar::reg

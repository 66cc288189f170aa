#pragma once
/// \file
/// The bytes of the UR primary (30001) and secondary (30002) client interfaces that the
/// simulated controller sends (UR's "Client Interfaces" description, 5.x layout), as
/// Universal_Robots_Client_Library's PrimaryParser reads them. Big-endian throughout; every
/// package starts with `int32 size` (the whole package, size field included) and
/// `uint8 type`.
///
/// - On connect: a version message (type 20 robot message, source -2, message type 3):
///   `uint64 timestamp, int8 source, uint8 3, int8 name length, "URControl", uint8 major,
///   uint8 minor, int32 bugfix, int32 build, build date text`.
/// - Then robot state packages (type 16) at 10 Hz, each a sequence of sub-packages `uint32
///   size, uint8 type, fields`: robot mode data (0, 47 bytes), joint data (1, 251 bytes),
///   cartesian info (4, 101 bytes); the first package after connect also carries kinematics
///   info (5, 225 bytes) and configuration data (6, 445 bytes), which a controller sends when
///   a client connects.
/// - Program runtime errors and textmsg() lines: text messages (robot message type 0).
/// Timestamps are milliseconds of simulated time since the controller's boot.

#include <cstdint>
#include <string>
#include <vector>

#include "aecal/sim_servers/sim_controller.hpp"

namespace aecal::sim_servers::primary {

inline constexpr std::uint8_t kRobotState = 16, kRobotMessage = 20;
inline constexpr std::uint8_t kRobotModeData = 0, kJointData = 1, kCartesianInfo = 4,
                              kKinematicsInfo = 5, kConfigurationData = 6;
inline constexpr std::uint8_t kTextMessage = 0, kVersionMessage = 3;
/// Robot type of a UR5 in configuration data (URCL's RobotType: UR5 = 1).
inline constexpr std::int32_t kRobotTypeUr5 = 1;
/// Robot message source of the controller's messages.
inline constexpr std::int8_t kSourceController = -2;

/// The version message a client receives on connect.
std::vector<std::uint8_t> versionMessage(const ur::rtde::ControllerVersion& version, double t_s);
/// A robot state package for `s`; `first` adds kinematics info and configuration data.
std::vector<std::uint8_t> robotStatePackage(const ControllerSnapshot& s, bool first);
/// A text message (robot message type 0).
std::vector<std::uint8_t> textMessage(const std::string& text, double t_s);

}  // namespace aecal::sim_servers::primary

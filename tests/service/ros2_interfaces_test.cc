// The ROS 2 interface package deploy/ros2/deformd mirrors deformd's own IDL types field for field:
// same structs, same field names, types and order (CDR has no field names, so order is the wire),
// the status enum as uint32 constants in the enum's order, and every file listed in the package's
// CMakeLists.txt. A field added to idl/deformd/ without its .msg/.srv twin fails here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace {

const std::string kIdl = DEFORMD_SOURCE_DIR "/idl/deformd/";
const std::string kRos2 = DEFORMD_SOURCE_DIR "/deploy/ros2/deformd/";

struct Field {
  std::string type;
  std::string name;
  bool operator==(const Field& o) const { return type == o.type && name == o.name; }
};

std::ostream& operator<<(std::ostream& out, const Field& f) {
  return out << f.type << " " << f.name;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot read " << path;
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

// An IDL file's text without // comments and preprocessor lines.
std::string IdlBody(const std::string& path) {
  std::istringstream in(ReadFile(path));
  std::string line, out;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find("//"));
    if (Trim(line).rfind('#', 0) == 0) continue;
    out += line + "\n";
  }
  return out;
}

// The ROS 2 .msg type of an IDL member type, as rosidl would write it in package deformd.
std::string RosType(const std::string& idl, const std::vector<std::string>& enums) {
  static const std::map<std::string, std::string> kBasic = {
      {"string", "string"}, {"boolean", "bool"},  {"double", "float64"}, {"float", "float32"},
      {"octet", "byte"},    {"uint8", "uint8"},   {"int8", "int8"},      {"uint16", "uint16"},
      {"int16", "int16"},   {"uint32", "uint32"}, {"int32", "int32"},    {"uint64", "uint64"},
      {"int64", "int64"}};
  static const std::regex kSequence(R"(sequence\s*<\s*(.+?)\s*>)");
  static const std::regex kScoped(R"((\w+)::msg::(\w+))");
  std::smatch m;
  if (std::regex_match(idl, m, kSequence)) return RosType(m[1], enums) + "[]";
  if (const auto b = kBasic.find(idl); b != kBasic.end()) return b->second;
  if (std::find(enums.begin(), enums.end(), idl) != enums.end()) return "uint32";  // CDR enum
  if (std::regex_match(idl, m, kScoped)) {
    return m[1] == "deformd" ? std::string(m[2]) : std::string(m[1]) + "/" + std::string(m[2]);
  }
  ADD_FAILURE() << "no ROS 2 type known for the IDL type " << idl;
  return idl;
}

struct IdlFile {
  std::map<std::string, std::vector<Field>> structs;  // struct name -> fields as ROS 2 types
  std::map<std::string, std::vector<std::string>> enums;
};

IdlFile ParseIdl(const std::string& path) {
  const std::string body = IdlBody(path);
  IdlFile file;
  static const std::regex kEnum(R"(enum\s+(\w+)\s*\{([^}]*)\})");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), kEnum);
       it != std::sregex_iterator(); ++it) {
    std::vector<std::string> values;
    std::istringstream list((*it)[2].str());
    std::string v;
    while (std::getline(list, v, ',')) {
      if (!Trim(v).empty()) values.push_back(Trim(v));
    }
    file.enums[(*it)[1]] = values;
  }
  std::vector<std::string> enum_names;
  for (const auto& [name, values] : file.enums) enum_names.push_back(name);
  static const std::regex kStruct(R"(struct\s+(\w+)\s*\{([^}]*)\})");
  static const std::regex kMember(R"(^\s*(.+?)\s+(\w+)\s*;\s*$)");
  for (auto it = std::sregex_iterator(body.begin(), body.end(), kStruct);
       it != std::sregex_iterator(); ++it) {
    std::vector<Field> fields;
    std::istringstream members((*it)[2].str());
    std::string line;
    while (std::getline(members, line)) {
      std::smatch m;
      if (std::regex_match(line, m, kMember)) fields.push_back({RosType(m[1], enum_names), m[2]});
    }
    file.structs[(*it)[1]] = fields;
  }
  return file;
}

struct MsgPart {
  std::vector<Field> fields;
  std::vector<std::pair<std::string, std::string>> constants;  // name, value
};

// A .msg file, or one part of a .srv file (request before "---", response after).
std::vector<MsgPart> ParseMsg(const std::string& path) {
  std::istringstream in(ReadFile(path));
  std::vector<MsgPart> parts(1);
  std::string line;
  static const std::regex kConstant(R"((\S+)\s+(\w+)\s*=\s*(\S+))");
  static const std::regex kField(R"((\S+)\s+(\w+))");
  while (std::getline(in, line)) {
    line = Trim(line.substr(0, line.find('#')));
    if (line.empty()) continue;
    if (line == "---") {
      parts.emplace_back();
      continue;
    }
    std::smatch m;
    if (std::regex_match(line, m, kConstant)) {
      parts.back().constants.emplace_back(m[2], m[3]);
    } else if (std::regex_match(line, m, kField)) {
      parts.back().fields.push_back({m[1], m[2]});
    } else {
      ADD_FAILURE() << path << ": cannot read the line '" << line << "'";
    }
  }
  return parts;
}

TEST(Ros2Interfaces, EveryMessageMirrorsItsIdlStructFieldForField) {
  const std::map<std::string, std::string> idl_of = {
      {"ObjectStatus", "msg/ServiceStatus.idl"},
      {"ServiceStatus", "msg/ServiceStatus.idl"},
      {"TrajectorySample", "msg/TrajectorySample.idl"},
      {"TrajectoryChunk", "msg/TrajectoryChunk.idl"}};
  for (const auto& [name, idl] : idl_of) {
    SCOPED_TRACE(name);
    const IdlFile file = ParseIdl(kIdl + idl);
    ASSERT_EQ(file.structs.count(name), 1u) << idl << " has no struct " << name;
    const auto parts = ParseMsg(kRos2 + "msg/" + name + ".msg");
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_FALSE(file.structs.at(name).empty());
    EXPECT_EQ(parts[0].fields, file.structs.at(name));
  }
}

// `constants` are the values of `enums`' IDL enums one after the other, each from 0 in order.
void ExpectEnumConstants(const std::vector<std::pair<std::string, std::string>>& constants,
                         const IdlFile& file, const std::vector<std::string>& enums) {
  std::vector<std::pair<std::string, std::string>> want;
  for (const std::string& e : enums) {
    const auto& values = file.enums.at(e);
    for (std::size_t i = 0; i < values.size(); ++i) want.emplace_back(values[i], std::to_string(i));
  }
  EXPECT_EQ(constants, want);
}

TEST(Ros2Interfaces, PlanServiceMirrorsRequestResponseAndItsEnumsInOrder) {
  const IdlFile file = ParseIdl(kIdl + "srv/Plan.idl");
  const auto parts = ParseMsg(kRos2 + "srv/Plan.srv");
  ASSERT_EQ(parts.size(), 2u) << "Plan.srv needs one --- between request and response";
  EXPECT_EQ(parts[0].fields, file.structs.at("Plan_Request"));
  EXPECT_EQ(parts[1].fields, file.structs.at("Plan_Response"));
  ExpectEnumConstants(parts[0].constants, file, {"PathQuality"});
  ExpectEnumConstants(parts[1].constants, file, {"PlanStatus", "PathQuality"});
}

TEST(Ros2Interfaces, PackageBuildsEveryInterfaceFileAndDependsOnWhatTheyUse) {
  const std::string cmake = ReadFile(kRos2 + "CMakeLists.txt");
  for (const char* f : {"msg/ObjectStatus.msg", "msg/ServiceStatus.msg", "msg/TrajectorySample.msg",
                        "msg/TrajectoryChunk.msg", "srv/Plan.srv"}) {
    EXPECT_NE(cmake.find(std::string("\"") + f + "\""), std::string::npos) << f;
  }
  const std::string package = ReadFile(kRos2 + "package.xml");
  EXPECT_NE(package.find("<name>deformd</name>"), std::string::npos);
  for (const char* dep : {"geometry_msgs", "std_msgs"}) {
    EXPECT_NE(package.find(std::string("<depend>") + dep + "</depend>"), std::string::npos) << dep;
    EXPECT_NE(cmake.find(std::string("find_package(") + dep + " REQUIRED)"), std::string::npos);
  }
  EXPECT_NE(package.find("<member_of_group>rosidl_interface_packages</member_of_group>"),
            std::string::npos);
}

}  // namespace

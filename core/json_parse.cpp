#include "core/json_parse.h"

#include <functional>
#include <set>
#include <vector>

#include "core/error.h"

namespace smokevis {

using json = nlohmann::json;

std::string escapeJsonPointerKey(const std::string& k) {
  std::string r;
  for (char c : k) {
    if (c == '~') r += "~0";
    else if (c == '/') r += "~1";
    else r += c;
  }
  return r;
}

namespace {

// A parser callback that tracks the JSON path and throws on a key seen twice in one object.
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& file) : file_(file) {}
  bool operator()(int, json::parse_event_t ev, json& parsed) {
    switch (ev) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        countElement();
        stack_.push_back(Frame{ev == json::parse_event_t::array_start, -1, {}, {}});
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        if (!stack_.empty()) stack_.pop_back();
        break;
      case json::parse_event_t::key: {
        Frame& f = stack_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second) throw InputError(file_, path(), "duplicate key (each key may appear once)");
        break;
      }
      case json::parse_event_t::value:
        countElement();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool array;
    long index;
    std::set<std::string> keys;
    std::string key;
  };
  void countElement() {
    if (!stack_.empty() && stack_.back().array) ++stack_.back().index;
  }
  std::string path() const {
    std::string s;
    for (const Frame& f : stack_) {
      s += '/';
      s += f.array ? std::to_string(f.index) : escapeJsonPointerKey(f.key);
    }
    return s;
  }
  std::string file_;
  std::vector<Frame> stack_;
};

}  // namespace

json parseJsonRejectingDuplicates(const std::string& text, const std::string& file) {
  DuplicateKeyCheck check(file);
  return json::parse(text, std::ref(check));
}

json parseJsonRejectingDuplicates(std::istream& in, const std::string& file) {
  DuplicateKeyCheck check(file);
  return json::parse(in, std::ref(check));
}

}  // namespace smokevis

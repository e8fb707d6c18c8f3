#pragma once
/// \file keys.hpp
/// The scene format's keys, each declared once, in a table of declarations per TOML table.
///
/// A declaration (Key) says what the key holds (a number in a range, an integer in [min, max], a
/// boolean, a string, one of some words, a pair of numbers), its unit and a one-line summary as
/// docs/scene-format.md gives them, where its value is stored (a function from the struct being
/// filled to the field) and its default, which is one of
///  - what the field holds before the key is read: the struct's initializer, or what an earlier
///    key of the table set (`stiffness_set` sets the stiffnesses that `kn` and `ks` default to);
///  - a rule, a function of what was read so far and of the reading's context, with its text for
///    the docs (`Rs`: 1.75 `Rt`);
///  - none: the key is required (with what to give), or absent means absent (`–` in the docs).
/// From the declarations come the reading of a table with its range checks (Table::read), the
/// unknown-key check (keys.cpp), `bdem check`'s listing of a table (Table::listing) and the
/// docs test (scene_key_docs). A key whose reading is more than one value in a range (a list of
/// ids, a pair of alternatives) has a reader of its own (`custom`), or is read by its table's
/// section after the others (`by_section`); the declaration still documents it.
///
/// Adding a key: one declaration in its table (io/scene/*.cpp) and its row in
/// docs/scene-format.md.
#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "io/scene/toml_reader.hpp"

namespace bdem::scene_io {

/// What a key holds.
enum class ValueKind : std::uint8_t {
  Table,       ///< a table (keys of the top level)
  TableArray,  ///< an array of tables (keys of the top level)
  Number,      ///< a finite number in a range
  Integer,     ///< an integer in [min, max]
  Id,          ///< a particle id, an integer >= 0
  Boolean,
  String,
  Word,  ///< one of a few strings
  Vec2,  ///< [x, y], two finite numbers
  Array  ///< an array, read by its section
};

/// A key's value as read from the scene or held by its field.
using Value = std::variant<double, std::int64_t, bool, std::string, std::pair<double, double>>;

/// The range of a number.
struct NumberRange {
  enum class Bound : std::uint8_t { Any, Positive, NonNegative, Interval };
  Bound bound = Bound::Any;
  Interval interval;
};
inline constexpr NumberRange kAnyNumber{};
inline constexpr NumberRange kPositive{NumberRange::Bound::Positive, {}};
inline constexpr NumberRange kNonNegative{NumberRange::Bound::NonNegative, {}};
/// [lo, hi]
constexpr NumberRange closed(double lo, double hi) { return {NumberRange::Bound::Interval, {lo, hi, false, false}}; }
/// [lo, hi)
constexpr NumberRange closed_open(double lo, double hi) {
  return {NumberRange::Bound::Interval, {lo, hi, false, true}};
}
/// (lo, hi]
constexpr NumberRange open_closed(double lo, double hi) {
  return {NumberRange::Bound::Interval, {lo, hi, true, false}};
}

/// The stage kinds a [[stages]] key belongs to: bit k for the k-th alternative of StageSpec::Params.
using KindMask = unsigned;
inline constexpr KindMask kEveryKind = ~0u;

/// What the docs, the unknown-key check and the messages know of a key.
struct KeyInfo {
  std::string name;
  ValueKind kind = ValueKind::Number;
  std::string unit;          ///< as docs/scene-format.md writes it; "" for none
  std::string summary;       ///< one line; the docs' description of the key starts with it
  std::string default_text;  ///< the docs' default: the value in TOML syntax, or the rule in words
  std::string required;      ///< non-empty: the key must be given, and this says what to give
  KindMask kinds = kEveryKind;
  std::string either;              ///< a scene gives this key or that one, not both (run.steps, run.duration)
  std::string example;             ///< top level, arrays of tables: how an entry is written, for messages
  std::vector<std::string> words;  ///< a word key: the words it takes
};

/// The keys of one TOML table, as the docs and the unknown-key check know them.
struct TableInfo {
  std::string name;  ///< "" the top level, "particles[]" an entry of that array, "run" [run]
  std::vector<KeyInfo> keys;
  [[nodiscard]] const KeyInfo* find(const std::string& key) const;
  [[nodiscard]] bool has(const std::string& key) const { return find(key) != nullptr; }
};

/// A value as the docs' default column and messages write it: 2650, true, "rod", [0, 0].
std::string value_text(const Value& v);
/// "a", "a or b", "a, b or c" of the words, each in quotes.
std::string quoted_alternatives(const std::vector<std::string>& words);

/// One key of a table whose values go into a T, read with a context C (what the defaults and
/// the checks need beyond the T: the scene read so far, an index).
template <class T, class C>
struct Key {
  KeyInfo info;
  NumberRange range;                          ///< Number
  std::int64_t min = 0, max = 0;              ///< Integer
  std::vector<std::string> words;             ///< Word, in the order messages list them
  std::function<Value(const T&)> get;         ///< the value the field holds
  std::function<void(T&, const Value&)> set;  ///< stores a value
  /// The default where the key is absent; null: the field keeps what it holds.
  std::function<Value(const T&, const C&)> rule;
  /// Runs after the value is stored: checks that involve other keys or the context.
  std::function<void(const Tab&, T&, C&)> check;
  /// Reads the key in place of the generic reading.
  std::function<void(const Tab&, T&, C&)> custom;
  bool by_section = false;  ///< read by the table's section after the others (not by Table::read)
  std::string listed;       ///< fmt format of the value in `bdem check`'s listing; "": not listed

  /// The default is `f(target, context)` where the key is absent; `text` is how the docs say it.
  template <class F>
  Key&& default_rule(std::string text, F f) && {
    info.default_text = std::move(text);
    rule = [f](const T& t, const C& c) { return Value(f(t, c)); };
    return std::move(*this);
  }
  /// The default is what the field holds, which the docs call `text` (a value that stands for
  /// another: a width of 0 is "square box").
  Key&& default_is(std::string text) && {
    info.default_text = std::move(text);
    return std::move(*this);
  }
  /// Absent means absent: a key of a pair of alternatives, or one that another replaces.
  Key&& no_default() && { return std::move(*this).default_is("–"); }
  /// The key must be given; `what` says what to give.
  Key&& required(std::string what) && {
    info.required = std::move(what);
    info.default_text = "**required**";
    return std::move(*this);
  }
  template <class F>
  Key&& then_check(F f) && {
    check = std::move(f);
    return std::move(*this);
  }
  /// Listed by `bdem check` as "name value unit", the value formatted by `format`.
  Key&& list(std::string format = "{}") && {
    listed = std::move(format);
    return std::move(*this);
  }
  Key&& for_kinds(KindMask mask) && {
    info.kinds = mask;
    return std::move(*this);
  }
  /// A scene gives this key or `other`, not both.
  Key&& either(std::string other) && {
    info.either = std::move(other);
    return std::move(*this);
  }

  /// The key's value as given in `t` (which holds it), checked against the key's range.
  [[nodiscard]] Value read_value(const Tab& t) const;
  /// Reads the key into `target` (its default where absent), then runs its check.
  void read(const Tab& t, T& target, C& context) const;
};

/// The declarations of one table's keys, in the order they are read and listed.
template <class T, class C>
class Table {
 public:
  Table(std::string name, std::vector<Key<T, C>> keys);

  [[nodiscard]] const TableInfo& info() const { return info_; }
  [[nodiscard]] const std::vector<Key<T, C>>& keys() const { return keys_; }
  /// The declaration of `key`. \pre the table has it.
  [[nodiscard]] const Key<T, C>& operator[](const std::string& key) const;

  /// Reads the keys that `pick` selects, in order, but those read by the section. The required
  /// ones among them are checked together when the first of them is reached, in order.
  template <class Pick>
  void read(const Tab& t, T& target, C& context, Pick pick) const;
  void read(const Tab& t, T& target, C& context) const {
    read(t, target, context, [](const Key<T, C>&) { return true; });
  }
  /// The keys that `pick` selects that `t` lacks but must have: refused, the first in order.
  template <class Pick>
  void require(const Tab& t, Pick pick) const;

  /// "key value unit, ..." of the listed keys, for `bdem check`.
  [[nodiscard]] std::string listing(const T& target) const;

 private:
  std::string name_;
  std::vector<Key<T, C>> keys_;
  TableInfo info_;
};

/// The member `m` of the part of a T that `part` gives (a function from the T to a struct in
/// it), as a key's field: `member_of(material, &MaterialParams::kn)`.
template <class P, class M>
constexpr auto member_of(P part, M m) {
  return [ part, m ](auto& t) -> auto& { return std::invoke(m, part(t)); };
}

/// Builds the declarations of a table whose values go into a T (see Key).
///
/// `field` gives, of the T, the field that holds the key's value: a member of the T
/// (`&ParticleSpec::x`), a member of a part of it (member_of), or a function from the T to the
/// field (a pair of numbers: `[](auto& w) { return std::tie(w.px, w.py); }`).
template <class T, class C>
struct Keys {
  using K = Key<T, C>;

  template <class F>
  static K number(std::string name, NumberRange range, std::string unit, std::string summary, F field) {
    K k = base(std::move(name), ValueKind::Number, std::move(unit), std::move(summary));
    k.range = range;
    k.get = [field](const T& t) { return Value(static_cast<double>(std::invoke(field, t))); };
    k.set = [field](T& t, const Value& v) { std::invoke(field, t) = std::get<double>(v); };
    return k;
  }
  template <class F>
  static K integer(std::string name, std::int64_t min, std::int64_t max, std::string unit, std::string summary,
                   F field) {
    K k = base(std::move(name), ValueKind::Integer, std::move(unit), std::move(summary));
    k.min = min;
    k.max = max;
    bind_integer(k, field);
    return k;
  }
  template <class F>
  static K id(std::string name, std::string summary, F field) {
    K k = base(std::move(name), ValueKind::Id, "", std::move(summary));
    bind_integer(k, field);
    return k;
  }
  template <class F>
  static K boolean(std::string name, std::string summary, F field) {
    K k = base(std::move(name), ValueKind::Boolean, "", std::move(summary));
    k.get = [field](const T& t) { return Value(static_cast<bool>(std::invoke(field, t))); };
    k.set = [field](T& t, const Value& v) { std::invoke(field, t) = std::get<bool>(v); };
    return k;
  }
  template <class F>
  static K string(std::string name, std::string summary, F field) {
    K k = base(std::move(name), ValueKind::String, "", std::move(summary));
    k.get = [field](const T& t) { return Value(std::string(std::invoke(field, t))); };
    k.set = [field](T& t, const Value& v) { std::invoke(field, t) = std::get<std::string>(v); };
    return k;
  }
  /// `field` returns a tuple of references to two doubles (std::tie).
  template <class F>
  static K vec2(std::string name, std::string unit, std::string summary, F field) {
    K k = base(std::move(name), ValueKind::Vec2, std::move(unit), std::move(summary));
    k.get = [field](const T& t) {
      const auto [x, y] = std::invoke(field, t);
      return Value(std::pair<double, double>(x, y));
    };
    k.set = [field](T& t, const Value& v) {
      const auto& [x, y] = std::get<std::pair<double, double>>(v);
      std::invoke(field, t) = std::tie(x, y);
    };
    return k;
  }
  /// One of `choices` (word, the field's value for it); the default is the word of the value
  /// the field holds (the first such word).
  template <class F, class V = std::remove_cvref_t<std::invoke_result_t<F, T&>>>
  static K word(std::string name, std::string summary, std::vector<std::pair<std::string, V>> choices, F field) {
    K k = base(std::move(name), ValueKind::Word, "", std::move(summary));
    for (const auto& c : choices) k.words.push_back(c.first);
    k.get = [field, choices](const T& t) {
      for (const auto& [w, v] : choices)
        if (std::invoke(field, t) == v) return Value(w);
      throw std::logic_error("scene key: a value without a word");
    };
    k.set = [field, choices](T& t, const Value& v) {
      for (const auto& [w, x] : choices)
        if (w == std::get<std::string>(v)) std::invoke(field, t) = x;
    };
    return k;
  }
  /// One of `words`, with what each does stored by `apply` and the default `fixed`.
  template <class F>
  static K action(std::string name, std::string summary, std::vector<std::string> words, std::string fixed, F apply) {
    K k = base(std::move(name), ValueKind::Word, "", std::move(summary));
    k.words = std::move(words);
    k.get = [fixed](const T&) { return Value(fixed); };
    k.set = [apply](T& t, const Value& v) { apply(t, std::get<std::string>(v)); };
    return k;
  }
  /// Read by `read(tab, target, context)` at its place in the table.
  template <class F>
  static K custom(std::string name, ValueKind kind, std::string unit, std::string summary, F read) {
    K k = base(std::move(name), kind, std::move(unit), std::move(summary));
    k.custom = std::move(read);
    return k;
  }
  /// Read by the table's section once the others are read.
  static K by_section(std::string name, ValueKind kind, std::string unit, std::string summary) {
    K k = base(std::move(name), kind, std::move(unit), std::move(summary));
    k.by_section = true;
    return k;
  }

 private:
  /// The key's value is the integer field `field` returns (of whatever integer type).
  template <class F>
  static void bind_integer(K& k, F field) {
    using V = std::remove_cvref_t<std::invoke_result_t<F, T&>>;
    k.get = [field](const T& t) { return Value(static_cast<std::int64_t>(std::invoke(field, t))); };
    k.set = [field](T& t, const Value& v) { std::invoke(field, t) = static_cast<V>(std::get<std::int64_t>(v)); };
  }
  static K base(std::string name, ValueKind kind, std::string unit, std::string summary) {
    K k;
    k.info.name = std::move(name);
    k.info.kind = kind;
    k.info.unit = std::move(unit);
    k.info.summary = std::move(summary);
    return k;
  }
};

// ---------------------------------------------------------------------------------------------

/// The value of key `info` as given in `t`, checked against its range or its words.
Value read_number(const Tab& t, const std::string& key, const NumberRange& range);
Value read_word(const Tab& t, const std::string& key, const std::vector<std::string>& words);

template <class T, class C>
Value Key<T, C>::read_value(const Tab& t) const {
  const std::string& k = info.name;
  switch (info.kind) {
    case ValueKind::Number:
      return read_number(t, k, range);
    case ValueKind::Integer:
      return t.integer(k, 0, min, max);
    case ValueKind::Id:
      return static_cast<std::int64_t>(t.gid(*t.get(k), k));
    case ValueKind::Boolean:
      return t.boolean(k, false);
    case ValueKind::String:
      return t.string(k, "");
    case ValueKind::Word:
      return read_word(t, k, words);
    case ValueKind::Vec2:
      return t.vec2(k, {0, 0});
    default:
      throw std::logic_error("scene key " + k + ": no generic reading");
  }
}

template <class T, class C>
void Key<T, C>::read(const Tab& t, T& target, C& context) const {
  if (custom) {
    custom(t, target, context);
    return;
  }
  if (t.has(info.name))
    set(target, read_value(t));
  else if (rule)
    set(target, rule(target, context));
  if (check) check(t, target, context);
}

template <class T, class C>
Table<T, C>::Table(std::string name, std::vector<Key<T, C>> keys) : name_(std::move(name)), keys_(std::move(keys)) {
  info_.name = name_;
  const T fresh{};
  for (auto& k : keys_) {
    if (k.info.default_text.empty() && k.get) k.info.default_text = value_text(k.get(fresh));
    if (k.info.kind == ValueKind::Word) k.info.words = k.words;
    info_.keys.push_back(k.info);
  }
}

template <class T, class C>
const Key<T, C>& Table<T, C>::operator[](const std::string& key) const {
  for (const auto& k : keys_)
    if (k.info.name == key) return k;
  throw std::logic_error("scene table " + name_ + ": no key " + key);
}

template <class T, class C>
template <class Pick>
void Table<T, C>::require(const Tab& t, Pick pick) const {
  for (const auto& k : keys_)
    if (!k.info.required.empty() && pick(k) && !t.has(k.info.name)) t.missing(k.info.name, k.info.required);
}

template <class T, class C>
template <class Pick>
void Table<T, C>::read(const Tab& t, T& target, C& context, Pick pick) const {
  bool required_checked = false;
  for (const auto& k : keys_) {
    if (k.by_section || !pick(k)) continue;
    if (!k.info.required.empty() && !required_checked) {
      require(t, pick);
      required_checked = true;
    }
    k.read(t, target, context);
  }
}

template <class T, class C>
std::string Table<T, C>::listing(const T& target) const {
  std::vector<std::string> parts;
  for (const auto& k : keys_) {
    if (k.listed.empty()) continue;
    const std::string v = std::visit(
        [&](const auto& x) -> std::string {
          if constexpr (std::is_same_v<std::remove_cvref_t<decltype(x)>, std::pair<double, double>>)
            return value_text(x);
          else
            return fmt::format(fmt::runtime(k.listed), x);
        },
        k.get(target));
    parts.push_back(k.info.unit.empty() ? fmt::format("{} {}", k.info.name, v)
                                        : fmt::format("{} {} {}", k.info.name, v, k.info.unit));
  }
  return fmt::format("{}", fmt::join(parts, ", "));
}

// ---------------------------------------------------------------------------------------------
// The registry: every table of the format.

/// Every table of the format, in the order messages name them ("'every' is a key of [output]
/// and [checkpoint]"): the top level, then its tables.
const std::vector<const TableInfo*>& all_tables();
/// The table named `name` (see TableInfo::name); nullptr for none.
const TableInfo* table_info(const std::string& name);

/// Refuses unknown keys and tables of the wrong type, reporting the first problem in file order.
void check_keys(const Source& src, const toml::value& root);

/// Where --set gives one key of a pair of alternatives (run.steps and run.duration, run.dt and
/// run.dt_factor), drops the other from the file's table.
void resolve_alternatives(toml::value& root, const std::set<std::string>& set_keys);

}  // namespace bdem::scene_io

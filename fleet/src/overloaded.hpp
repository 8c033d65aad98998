#pragma once
// std::visit with one lambda per alternative: std::visit(Overloaded{[](const A&) {...}, ...}, v).
// Internal to fleet/.

namespace wardfleet::fleet {

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;

}  // namespace wardfleet::fleet

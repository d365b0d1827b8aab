#pragma once
/// Overloaded{f, g, ...}: one callable from several lambdas, for std::visit with one case per
/// alternative; a missing alternative fails to compile.

namespace ntraycer {

template <typename... Fs>
struct Overloaded : Fs... {
    using Fs::operator()...;
};
template <typename... Fs>
Overloaded(Fs...) -> Overloaded<Fs...>;

}  // namespace ntraycer

// Training: options, backpropagation through time, Adam, the training loop.
#include <pamctl/error.hpp>
#include <pamctl/estimators/nn.hpp>
#include <stdexcept>

#include "nn_internal.hpp"

namespace pamctl::nn {

TrainResult train(Network&, const float*, const float*, std::size_t, const TrainOptions&) {
  throw std::logic_error("pamctl::nn::train: not implemented yet");
}

double loss_and_gradients(const Network&, const float*, const float*, std::size_t,
                          std::vector<Tensor>*) {
  throw std::logic_error("pamctl::nn::loss_and_gradients: not implemented yet");
}

}  // namespace pamctl::nn

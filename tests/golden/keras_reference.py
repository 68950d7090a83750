"""An independent numpy implementation of Keras 2 inference for the layers of the paper's model
(LSTM returning sequences, BatchNormalization, PReLU, Dense), written from Keras' documented
semantics, not from pamctl's converter. Used to make golden files because Keras is not
installed here; every formula follows keras/layers/recurrent.py and friends (Keras 2.x):

  LSTM: z = x_t @ kernel + h @ recurrent_kernel + bias, split in blocks i, f, c, o of `units`;
        i = ra(z_i), f = ra(z_f), c = f * c + i * tanh(z_c), o = ra(z_o), h = o * tanh(c);
        ra = sigmoid, or hard_sigmoid(x) = clip(0.2 x + 0.5, 0, 1) in Keras 2.
  BatchNormalization (inference): gamma * (x - moving_mean) / sqrt(moving_variance + eps) + beta.
  PReLU: max(x, 0) + alpha * min(x, 0), alpha broadcast over the batch axis (shape (T, units)).
  Dense: x @ kernel + bias, on every time step.
"""
import numpy as np


def _ra(name):
    if name == "sigmoid":
        return lambda x: 1.0 / (1.0 + np.exp(-x))
    if name == "hard_sigmoid":
        return lambda x: np.clip(0.2 * x + 0.5, 0.0, 1.0)
    raise ValueError(name)


def forward(weights, config, x):
    """Outputs for every time step: x is (batch, T, features); returns (batch, T, outputs)."""
    w = [np.asarray(a, np.float64) for a in weights]
    y = np.asarray(x, np.float64)
    k = 0
    for layer in config["config"]["layers"]:
        cls, cfg = layer["class_name"], layer["config"]
        if cls == "LSTM":
            kernel, rec, bias = w[k], w[k + 1], w[k + 2]
            k += 3
            u = cfg["units"]
            ra = _ra(cfg["recurrent_activation"])
            batch, steps, _ = y.shape
            h = np.zeros((batch, u))
            c = np.zeros((batch, u))
            seq = np.zeros((batch, steps, u))
            for t in range(steps):
                z = y[:, t, :] @ kernel + h @ rec + bias
                i = ra(z[:, :u])
                f = ra(z[:, u:2 * u])
                c = f * c + i * np.tanh(z[:, 2 * u:3 * u])
                o = ra(z[:, 3 * u:])
                h = o * np.tanh(c)
                seq[:, t, :] = h
            y = seq
        elif cls == "BatchNormalization":
            gamma, beta, mean, var = w[k:k + 4]
            k += 4
            y = gamma * (y - mean) / np.sqrt(var + cfg["epsilon"]) + beta
        elif cls == "PReLU":
            alpha = w[k]
            k += 1
            y = np.maximum(y, 0.0) + alpha * np.minimum(y, 0.0)
        elif cls == "Dense":
            y = y @ w[k] + w[k + 1]
            k += 2
        else:
            raise ValueError(cls)
    return y

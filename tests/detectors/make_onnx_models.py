#!/usr/bin/python3
"""Writes the tiny ONNX models of tests/detectors/onnx_detector_test.cc into DIR.

Run by the test itself (/usr/bin/python3, Debian's python3-onnx and numpy):
    /usr/bin/python3 tests/detectors/make_onnx_models.py DIR
Every model takes "input" [batch, 3, 64, 64] (float32, NCHW) at opset 11, as
MMDeploy exports them, and has K = 21 keypoints unless its name says otherwise.

- simcc_const.onnx: outputs simcc_x [batch, 21, 128] and simcc_y [batch, 21, 128]
  (split ratio 2) that do not depend on the input (an average pool over the
  whole 64x64 input, then a Gemm with zero weights whose bias is the output):
  keypoint k peaks at input pixel (X[k], Y[k]) with score S[k] (a Gaussian of
  2 bins); keypoint 20 has a maximum below 0 (no detection). The pool's kernel
  is the input size, so another input size is an error in the network.
- heatmap_const.onnx: heatmaps [batch, 21, 16, 16] (stride 4), input-independent
  the same way: Gaussians of sigma 1.5 heatmap px centred at (XH[k], YH[k]) / 4,
  peak S[k].
- simcc_dot.onnx: the x (y) bins are the input's column (row) sums, summed
  over channels / 3, convolved with a Gaussian of 2 bins centred at 2 * column
  (row): every keypoint lands on the brightest blob of the crop.
- heatmap_dot.onnx: heatmaps [batch, 21, 64, 64] = the channel mean of the
  input (stride 1): every keypoint lands on the brightest blob.
- simcc_k20.onnx: simcc_const with 20 keypoints (a shape the detector rejects).
- not_onnx.onnx: a text file.
- truth.txt: "k X Y S XH YH" per keypoint of the constant models (input pixels).
"""

import sys

import numpy as np

try:
    import onnx
    from onnx import TensorProto, helper, numpy_helper
except ImportError:
    sys.stderr.write("make_onnx_models.py: needs python3-onnx (Debian package)\n")
    sys.exit(2)

SIZE = 64    # input width = height, px
RATIO = 2    # SimCC split ratio
BINS = SIZE * RATIO
STRIDE = 4   # heatmap stride of heatmap_const
HM = SIZE // STRIDE
K = 21

# Known locations (input px) and scores of the constant models: spread over
# the input, half- and quarter-pixel positions included.
X = np.array([8 + 2.5 * k for k in range(K)])
Y = np.array([56 - 2.25 * k for k in range(K)])
S = np.array([0.5 + 0.02 * k for k in range(K)])
S[20] = -0.5
# The heatmap model's locations stay 4 heatmap px (16 input px) inside the
# border, where DARK's blur and the quarter offset have both neighbours.
XH = np.array([16 + 1.6 * k for k in range(K)])
YH = np.array([48 - 1.55 * k for k in range(K)])


def save(graph, path):
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 11)],
                              producer_name="handbench tests")
    onnx.checker.check_model(model)
    onnx.save(model, path)


def input_info():
    return helper.make_tensor_value_info("input", TensorProto.FLOAT, ["batch", 3, SIZE, SIZE])


def constant_model(outputs, path):
    """outputs: list of (name, array [k, ...]) produced for every batch element."""
    nodes = [
        helper.make_node("AveragePool", ["input"], ["pooled"], kernel_shape=[SIZE, SIZE]),
        helper.make_node("Flatten", ["pooled"], ["flat"], axis=1),
    ]
    inits, infos = [], []
    for name, values in outputs:
        values = values.astype(np.float32)
        n = values.size
        inits.append(numpy_helper.from_array(np.zeros((n, 3), np.float32), name + "_w"))
        inits.append(numpy_helper.from_array(values.reshape(n), name + "_b"))
        inits.append(numpy_helper.from_array(np.array([-1, *values.shape], np.int64),
                                             name + "_shape"))
        nodes.append(helper.make_node("Gemm", ["flat", name + "_w", name + "_b"], [name + "_g"],
                                      transB=1))
        nodes.append(helper.make_node("Reshape", [name + "_g", name + "_shape"], [name]))
        infos.append(helper.make_tensor_value_info(name, TensorProto.FLOAT,
                                                   ["batch", *values.shape]))
    save(helper.make_graph(nodes, path, [input_info()], infos, inits), path)


def simcc_bins(centres, scores, k):
    i = np.arange(BINS)
    return np.array([scores[j] * np.exp(-(i - RATIO * centres[j]) ** 2 / (2 * 2.0 ** 2))
                     if scores[j] > 0 else np.full(BINS, scores[j]) for j in range(k)])


def heatmaps():
    yy, xx = np.mgrid[0:HM, 0:HM]
    return np.array([S[k] * np.exp(-((xx - XH[k] / STRIDE) ** 2 + (yy - YH[k] / STRIDE) ** 2) /
                                   (2 * 1.5 ** 2)) if S[k] > 0 else np.full((HM, HM), S[k])
                     for k in range(K)])


def simcc_dot(path):
    g = np.exp(-(np.arange(BINS)[:, None] - RATIO * np.arange(SIZE)[None, :]) ** 2 /
               (2 * 2.0 ** 2)).astype(np.float32)  # [bins][pixels]
    inits = [
        numpy_helper.from_array(np.full((1, 3, SIZE, 1), 1 / 3, np.float32), "colsum_w"),
        numpy_helper.from_array(np.full((1, 3, 1, SIZE), 1 / 3, np.float32), "rowsum_w"),
        numpy_helper.from_array(np.tile(g, (K, 1)).reshape(K * BINS, 1, 1, SIZE), "gx_w"),
        numpy_helper.from_array(np.tile(g, (K, 1)).reshape(K * BINS, 1, SIZE, 1), "gy_w"),
        numpy_helper.from_array(np.array([-1, K, BINS], np.int64), "shape"),
    ]
    nodes = [
        helper.make_node("Conv", ["input", "colsum_w"], ["cols"], kernel_shape=[SIZE, 1]),   # [N, 1, 1, 64]
        helper.make_node("Conv", ["input", "rowsum_w"], ["rows"], kernel_shape=[1, SIZE]),   # [N, 1, 64, 1]
        helper.make_node("Conv", ["cols", "gx_w"], ["bx"], kernel_shape=[1, SIZE]),          # [N, K*bins, 1, 1]
        helper.make_node("Conv", ["rows", "gy_w"], ["by"], kernel_shape=[SIZE, 1]),
        helper.make_node("Reshape", ["bx", "shape"], ["simcc_x"]),
        helper.make_node("Reshape", ["by", "shape"], ["simcc_y"]),
    ]
    outs = [helper.make_tensor_value_info(n, TensorProto.FLOAT, ["batch", K, BINS])
            for n in ("simcc_x", "simcc_y")]
    save(helper.make_graph(nodes, path, [input_info()], outs, inits), path)


def heatmap_dot(path):
    inits = [numpy_helper.from_array(np.full((K, 3, 1, 1), 1 / 3, np.float32), "mean_w")]
    nodes = [helper.make_node("Conv", ["input", "mean_w"], ["heatmaps"], kernel_shape=[1, 1])]
    outs = [helper.make_tensor_value_info("heatmaps", TensorProto.FLOAT, ["batch", K, SIZE, SIZE])]
    save(helper.make_graph(nodes, path, [input_info()], outs, inits), path)


def main():
    if len(sys.argv) != 2:
        sys.stderr.write("usage: make_onnx_models.py DIR\n")
        sys.exit(1)
    out = sys.argv[1]
    constant_model([("simcc_x", simcc_bins(X, S, K)), ("simcc_y", simcc_bins(Y, S, K))],
                   out + "/simcc_const.onnx")
    constant_model([("heatmaps", heatmaps())], out + "/heatmap_const.onnx")
    constant_model([("simcc_x", simcc_bins(X, S, 20)), ("simcc_y", simcc_bins(Y, S, 20))],
                   out + "/simcc_k20.onnx")
    simcc_dot(out + "/simcc_dot.onnx")
    heatmap_dot(out + "/heatmap_dot.onnx")
    with open(out + "/not_onnx.onnx", "w") as f:
        f.write("this is not an ONNX model\n")
    with open(out + "/truth.txt", "w") as f:
        for k in range(K):
            f.write("%d %.17g %.17g %.17g %.17g %.17g\n" % (k, X[k], Y[k], S[k], XH[k], YH[k]))


if __name__ == "__main__":
    main()

"""Open3D reference timings: segment_plane(0.01, 3, 1000) + cluster_dbscan(0.02, 10).

Prints one line per capture: file, points, plane inliers, clusters (>= 200 points),
median plane ms, median dbscan ms over the repetitions.
"""
import glob
import os
import statistics
import sys
import time

import numpy as np
import open3d as o3d

REPS = int(os.environ.get("OPEN3D_REPS", "5"))


def main(data):
    files = sorted(glob.glob(os.path.join(data, "*.pcd")))
    print(f"open3d {o3d.__version__}, reps {REPS}")
    print("file\tpoints\tplane_inliers\tclusters\tplane_ms\tdbscan_ms\ttotal_ms")
    for path in files:
        pcd = o3d.io.read_point_cloud(path, remove_nan_points=True, remove_infinite_points=True)
        n = len(pcd.points)
        if n < 3:
            print(f"{os.path.basename(path)}\t{n}\t-\t-\t-\t-\t-")
            continue
        plane_t, db_t = [], []
        inliers, clusters = 0, 0
        for rep in range(REPS):
            o3d.utility.random.seed(rep)
            t0 = time.perf_counter()
            _, idx = pcd.segment_plane(0.01, 3, 1000)
            t1 = time.perf_counter()
            rest = pcd.select_by_index(idx, invert=True)
            t2 = time.perf_counter()
            labels = np.asarray(rest.cluster_dbscan(0.02, 10))
            t3 = time.perf_counter()
            plane_t.append((t1 - t0) * 1e3)
            db_t.append((t3 - t2) * 1e3)
            inliers = len(idx)
            if labels.size and labels.max() >= 0:
                counts = np.bincount(labels[labels >= 0])
                clusters = int((counts >= 200).sum())
        p, d = statistics.median(plane_t), statistics.median(db_t)
        print(f"{os.path.basename(path)}\t{n}\t{inliers}\t{clusters}\t{p:.1f}\t{d:.1f}\t{p + d:.1f}")


if __name__ == "__main__":
    main(sys.argv[1])

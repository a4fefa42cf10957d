"""Write a large training run for load measurements: the DeepRacer-on-AWS run of
../shared/logs/runs with its training simtrace rows repeated until ROWS rows, renumbered as
further episodes (20 per iteration, as the job runs them), in the job's own archive layout
beside its logs and metrics.

Usage: python3 scripts/big_run.py OUT.tar.gz ROWS
"""
import csv
import io
import pathlib
import sys
import tarfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
SOURCE = ROOT.parent / "shared" / "logs" / "runs" / "droa-2026-03-Spain_track.tar.gz"
PER_ITERATION = 20


def main():
    out, rows_wanted = sys.argv[1], int(sys.argv[2])
    with tarfile.open(SOURCE) as tar:
        members = [(m, tar.extractfile(m).read()) for m in tar.getmembers() if m.isfile()]
    training = [(m, b) for m, b in members if "training-simtrace" in m.name]
    folder = training[0][0].name.rsplit("/", 1)[0]
    header = None
    episodes = []  # each: list of CSV rows (lists), in order
    for _, data in sorted(training, key=lambda mb: mb[0].name):
        reader = csv.reader(io.StringIO(data.decode()))
        header = next(reader)
        for row in reader:
            if episodes and episodes[-1][0][0] == row[0]:
                episodes[-1].append(row)
            else:
                episodes.append([row])
    written = 0
    episode = 0
    with tarfile.open(out, "w:gz") as tar:
        for member, data in members:
            if "training-simtrace" not in member.name:
                tar.addfile(member, io.BytesIO(data))
        iteration = 0
        while written < rows_wanted:
            text = io.StringIO()
            writer = csv.writer(text, lineterminator="\n")
            writer.writerow(header)
            for _ in range(PER_ITERATION):
                source = episodes[episode % len(episodes)]
                for row in source:
                    writer.writerow([str(episode)] + row[1:])
                    written += 1
                episode += 1
            data = text.getvalue().encode()
            info = tarfile.TarInfo(f"{folder}/{iteration}-iteration.csv")
            info.size = len(data)
            tar.addfile(info, io.BytesIO(data))
            iteration += 1
    print(f"{out}: {written} rows, {episode} episodes, {iteration} iterations")


if __name__ == "__main__":
    main()

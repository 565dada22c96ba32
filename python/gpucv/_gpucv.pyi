# Type stubs of gpucv's compiled module (python/src/lib.rs). Arrays are numpy arrays of uint8
# or float32, HxW or HxWxC with C = 1, 3 (BGR) or 4.
from typing import Any, List, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[Any]

__version__: str

def GaussianBlur(src: Array, ksize: Tuple[int, int], sigmaX: float, dst: Optional[Array] = ..., sigmaY: float = ..., borderType: int = ...) -> Array:
    """cv2.GaussianBlur with a square kernel (sigmaY 0 or sigmaX)."""
def boxFilter(src: Array, ddepth: int, ksize: Tuple[int, int], dst: Optional[Array] = ..., anchor: Tuple[int, int] = ..., normalize: bool = ..., borderType: int = ...) -> Array:
    """cv2.boxFilter (ddepth -1 or CV_32F, centre anchor)."""
def blur(src: Array, ksize: Tuple[int, int], dst: Optional[Array] = ..., anchor: Tuple[int, int] = ..., borderType: int = ...) -> Array:
    """cv2.blur."""
def filter2D(src: Array, ddepth: int, kernel: Array, dst: Optional[Array] = ..., anchor: Tuple[int, int] = ..., delta: float = ..., borderType: int = ...) -> Array:
    """cv2.filter2D (correlation, centre anchor, delta 0)."""
def medianBlur(src: Array, ksize: int, dst: Optional[Array] = ...) -> Array:
    """cv2.medianBlur, ksize 3 or 5."""
def bilateralFilter(src: Array, d: int, sigmaColor: float, sigmaSpace: float, dst: Optional[Array] = ..., borderType: int = ...) -> Array:
    """cv2.bilateralFilter."""
def cvtColor(src: Array, code: int, dst: Optional[Array] = ...) -> Array:
    """cv2.cvtColor to grey (COLOR_BGR2GRAY, COLOR_RGB2GRAY, COLOR_BGRA2GRAY, COLOR_RGBA2GRAY)."""
def Sobel(src: Array, ddepth: int, dx: int, dy: int, dst: Optional[Array] = ..., ksize: int = ..., scale: float = ..., delta: float = ..., borderType: int = ...) -> Array:
    """cv2.Sobel (ddepth CV_32F; ksize 1, 3, 5, 7 or -1 for Scharr)."""
def Scharr(src: Array, ddepth: int, dx: int, dy: int, dst: Optional[Array] = ..., scale: float = ..., delta: float = ..., borderType: int = ...) -> Array:
    """cv2.Scharr."""
def Laplacian(src: Array, ddepth: int, dst: Optional[Array] = ..., ksize: int = ..., scale: float = ..., delta: float = ..., borderType: int = ...) -> Array:
    """cv2.Laplacian."""
def Canny(image: Array, threshold1: float, threshold2: float, edges: Optional[Array] = ..., apertureSize: int = ..., L2gradient: bool = ...) -> Array:
    """cv2.Canny on a grey image: uint8 0/255 edges."""
def pyrDown(src: Array, dst: Optional[Array] = ..., dstsize: Optional[Tuple[int, int]] = ..., borderType: int = ...) -> Array:
    """cv2.pyrDown (the default size)."""
def pyrUp(src: Array, dst: Optional[Array] = ..., dstsize: Optional[Tuple[int, int]] = ...) -> Array:
    """cv2.pyrUp."""
def resize(src: Array, dsize: Optional[Tuple[int, int]], dst: Optional[Array] = ..., fx: float = ..., fy: float = ..., interpolation: int = ...) -> Array:
    """cv2.resize (INTER_NEAREST, INTER_LINEAR, INTER_CUBIC, INTER_AREA)."""
def warpAffine(src: Array, M: Sequence[Sequence[float]], dsize: Tuple[int, int], dst: Optional[Array] = ..., flags: int = ..., borderMode: int = ..., borderValue: float = ...) -> Array:
    """cv2.warpAffine (WARP_INVERSE_MAP in flags; one border value for every channel)."""
def warpPerspective(src: Array, M: Sequence[Sequence[float]], dsize: Tuple[int, int], dst: Optional[Array] = ..., flags: int = ..., borderMode: int = ..., borderValue: float = ...) -> Array:
    """cv2.warpPerspective."""
def matchTemplate(image: Array, templ: Array, method: int, result: Optional[Array] = ..., mask: None = ...) -> Array:
    """cv2.matchTemplate (TM_SQDIFF, TM_CCORR_NORMED, TM_CCOEFF_NORMED) on grey images."""
def HoughLines(image: Array, rho: float, theta: float, threshold: int, lines: Optional[Array] = ..., srn: float = ..., stn: float = ..., min_theta: float = ..., max_theta: float = ...) -> npt.NDArray[np.float32]:
    """cv2.HoughLines on an edge map: N x 1 x 2 float32 (rho, theta), strongest first."""
def HoughLinesWithAccumulator(image: Array, rho: float, theta: float, threshold: int, lines: Optional[Array] = ..., srn: float = ..., stn: float = ..., min_theta: float = ..., max_theta: float = ...) -> npt.NDArray[np.float32]:
    """cv2.HoughLinesWithAccumulator: N x 3 float32 (rho, theta, votes)."""
def HoughLinesP(image: Array, rho: float, theta: float, threshold: int, lines: Optional[Array] = ..., minLineLength: float = ..., maxLineGap: float = ...) -> npt.NDArray[np.int32]:
    """cv2.HoughLinesP: N x 4 int32 segments (x1, y1, x2, y2) in cv2's order."""
def HoughCircles(image: Array, method: int, dp: float, minDist: float, circles: Optional[Array] = ..., param1: float = ..., param2: float = ..., minRadius: int = ..., maxRadius: int = ...) -> Optional[npt.NDArray[np.float32]]:
    """cv2.HoughCircles with HOUGH_GRADIENT: 1 x N x 3 float32 (x, y, radius), strongest first, or None."""
def kmeans(data: npt.NDArray[np.float32], K: int, bestLabels: None, criteria: Tuple[int, int, float], attempts: int, flags: int, centers: None = ...) -> Tuple[float, npt.NDArray[np.int32], npt.NDArray[np.float32]]:
    """cv2.kmeans (KMEANS_PP_CENTERS or KMEANS_RANDOM_CENTERS): (compactness, labels, centers)."""
def setRNGSeed(seed: int) -> None:
    """cv2.setRNGSeed: the generator kmeans draws from."""
def connectedComponents(image: Array, labels: None = ..., connectivity: int = ..., ltype: int = ...) -> Tuple[int, npt.NDArray[np.int32]]:
    """cv2.connectedComponents: (n, labels); labels in the raster order of each component's first pixel."""
def connectedComponentsWithStats(image: Array, labels: None = ..., stats: None = ..., centroids: None = ..., connectivity: int = ..., ltype: int = ...) -> Tuple[int, npt.NDArray[np.int32], npt.NDArray[np.int32], npt.NDArray[np.float64]]:
    """cv2.connectedComponentsWithStats: (n, labels, stats, centroids), cv2's up to label order."""
def pyrMeanShiftFiltering(src: npt.NDArray[np.uint8], sp: float, sr: float, dst: None = ..., maxLevel: int = ..., termcrit: Tuple[int, int, float] = ...) -> npt.NDArray[np.uint8]:
    """cv2.pyrMeanShiftFiltering on a uint8 HxWx3 image, bit-exact."""
def findChessboardCorners(image: Array, patternSize: Tuple[int, int], corners: None = ..., flags: Optional[int] = ...) -> Tuple[bool, npt.NDArray[np.float32]]:
    """cv2.findChessboardCorners: (found, N x 2 float32 corners in cv2's order, 0 x 2 if not found); flags ignored."""
def cornerSubPix(image: Array, corners: npt.NDArray[np.float32], winSize: Tuple[int, int], zeroZone: Tuple[int, int], criteria: Tuple[int, int, float]) -> npt.NDArray[np.float32]:
    """cv2.cornerSubPix (also in place into a float32 corners array)."""
def calibrateCamera(objectPoints: Sequence[Array], imagePoints: Sequence[Array], imageSize: Tuple[int, int], cameraMatrix: Optional[Array], distCoeffs: Optional[Array], rvecs: None = ..., tvecs: None = ..., flags: int = ..., criteria: Optional[Tuple[int, int, float]] = ...) -> Tuple[float, npt.NDArray[np.float64], npt.NDArray[np.float64], Tuple[npt.NDArray[np.float64], ...], Tuple[npt.NDArray[np.float64], ...]]:
    """cv2.calibrateCamera for planar targets, flags 0: (rms, K, dist 1x5, rvecs, tvecs)."""
def stereoCalibrate(objectPoints: Sequence[Array], imagePoints1: Sequence[Array], imagePoints2: Sequence[Array], cameraMatrix1: Array, distCoeffs1: Optional[Array], cameraMatrix2: Array, distCoeffs2: Optional[Array], imageSize: Tuple[int, int], R: None = ..., T: None = ..., E: None = ..., F: None = ..., flags: int = ..., criteria: Optional[Tuple[int, int, float]] = ...) -> Tuple[float, Array, Array, Array, Array, Array, Array, Array, Array]:
    """cv2.stereoCalibrate with CALIB_FIX_INTRINSIC: (rms, K1, D1, K2, D2, R, T, E, F)."""
def PCACompute(data: Array, mean: Optional[Array], eigenvectors: None = ..., maxComponents: int = ..., retainedVariance: Optional[float] = ...) -> Tuple[Array, Array]:
    """cv2.PCACompute (samples as rows): (mean 1 x D, eigenvectors K x D); float32 products on the GPU."""
def PCACompute2(data: Array, mean: Optional[Array], eigenvectors: None = ..., eigenvalues: None = ..., maxComponents: int = ..., retainedVariance: Optional[float] = ...) -> Tuple[Array, Array, Array]:
    """cv2.PCACompute2: (mean 1 x D, eigenvectors K x D, eigenvalues K x 1)."""
def PCAProject(data: Array, mean: Array, eigenvectors: Array, result: None = ...) -> Array:
    """cv2.PCAProject: N x K coordinates."""
def PCABackProject(data: Array, mean: Array, eigenvectors: Array, result: None = ...) -> Array:
    """cv2.PCABackProject: N x D samples."""
def goodFeaturesToTrack(image: Array, maxCorners: int, qualityLevel: float, minDistance: float, corners: Optional[Array] = ..., mask: None = ..., blockSize: int = ..., useHarrisDetector: bool = ..., k: float = ...) -> npt.NDArray[np.float32]:
    """cv2.goodFeaturesToTrack: N x 1 x 2 float32 corners."""
def calcOpticalFlowPyrLK(prevImg: Array, nextImg: Array, prevPts: npt.NDArray[np.float32], nextPts: Optional[Array] = ..., status: Optional[Array] = ..., err: Optional[Array] = ..., winSize: Tuple[int, int] = ..., maxLevel: int = ...) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.uint8], npt.NDArray[np.float32]]:
    """cv2.calcOpticalFlowPyrLK: (nextPts, status, err)."""
def imread(filename: str, flags: int = ...) -> Array:
    """cv2.imread through gpucv's readers; raises OSError instead of returning None."""
def imwrite(filename: str, img: Array) -> bool:
    """cv2.imwrite, atomically; raises OSError on failure."""

class DMatch:
    """A match, as cv2.DMatch (imgIdx is always 0)."""
    queryIdx: int
    trainIdx: int
    imgIdx: int
    distance: float

class KeyPoint:
    """A keypoint, as cv2.KeyPoint (class_id is always -1)."""
    pt: Tuple[float, float]
    size: float
    angle: float
    response: float
    octave: int
    class_id: int

class SIFT:
    """SIFT on the GPU with cv2.SIFT's semantics; uint8 grey or BGR input, keypoints sorted by position."""
    @staticmethod
    def create(nfeatures: int = ..., nOctaveLayers: int = ..., contrastThreshold: float = ..., edgeThreshold: float = ..., sigma: float = ..., rootSIFT: bool = ...) -> "SIFT": ...
    def detect(self, image: Array, mask: Optional[Array] = ...) -> List[KeyPoint]: ...
    def detectAndCompute(self, image: Array, mask: Optional[Array]) -> Tuple[List[KeyPoint], Optional[npt.NDArray[np.float32]]]: ...
    def compute(self, image: Array, keypoints: Sequence[Any], descriptors: None = ...) -> Tuple[List[KeyPoint], Optional[npt.NDArray[np.float32]]]: ...
    def descriptorSize(self) -> int: ...

class ORB:
    """ORB on the GPU: cv2.ORB's keypoints; 32-byte descriptors from gpucv's own pattern (match them with gpucv's)."""
    @staticmethod
    def create(nfeatures: int = ..., scaleFactor: float = ..., nlevels: int = ..., edgeThreshold: int = ..., firstLevel: int = ..., WTA_K: int = ..., scoreType: int = ..., patchSize: int = ..., fastThreshold: int = ...) -> "ORB": ...
    def detect(self, image: Array, mask: Optional[Array] = ...) -> List[KeyPoint]: ...
    def detectAndCompute(self, image: Array, mask: Optional[Array]) -> Tuple[List[KeyPoint], Optional[npt.NDArray[np.uint8]]]: ...
    def descriptorSize(self) -> int: ...

def ORB_create(nfeatures: int = ..., scaleFactor: float = ..., nlevels: int = ..., edgeThreshold: int = ..., firstLevel: int = ..., WTA_K: int = ..., scoreType: int = ..., patchSize: int = ..., fastThreshold: int = ...) -> ORB: ...

def SIFT_create(nfeatures: int = ..., nOctaveLayers: int = ..., contrastThreshold: float = ..., edgeThreshold: float = ..., sigma: float = ..., rootSIFT: bool = ...) -> SIFT: ...

class Stitcher:
    """Panoramas on the GPU (SIFT, RANSAC, gains, multi-band; spherical for PANORAMA, planar for SCANS); stitch() gives (status, BGR uint8 pano or None)."""
    @staticmethod
    def create(mode: int = ...) -> "Stitcher": ...
    def stitch(self, images: Sequence[Array], masks: None = ...) -> Tuple[int, Optional[npt.NDArray[np.uint8]]]: ...
    def setWaveCorrection(self, flag: bool) -> None: ...
    def waveCorrection(self) -> bool: ...
    def setPanoConfidenceThresh(self, conf_thresh: float) -> None: ...
    def panoConfidenceThresh(self) -> float: ...
    def setFeaturesFinder(self, features_finder: Any) -> None: ...
    def setWarper(self, warper: str) -> None: ...
    def warper(self) -> str: ...
    def setBlender(self, blender: str, num_bands: int = ...) -> None: ...
    def setExposureCompensation(self, flag: bool) -> None: ...
    def exposureCompensation(self) -> bool: ...

def Stitcher_create(mode: int = ...) -> Stitcher: ...

class BFMatcher:
    """Brute-force descriptor matching on the GPU, as cv2.BFMatcher (L1, L2, Hamming; crossCheck; masks)."""
    def __init__(self, normType: int = ..., crossCheck: bool = ...) -> None: ...
    def knnMatch(self, queryDescriptors: Array, trainDescriptors: Array, k: int, mask: Optional[Array] = ...) -> List[List[DMatch]]: ...
    def match(self, queryDescriptors: Array, trainDescriptors: Array, mask: Optional[Array] = ...) -> List[DMatch]: ...

class StereoSGM:
    """Semi-global matching on census costs; compute() gives float32 pixels, +inf invalid."""
    def __init__(self, minDisparity: int = ..., numDisparities: int = ..., P1: int = ..., P2: int = ..., paths: int = ..., censusSize: Tuple[int, int] = ..., censusThreshold: int = ..., uniqueness: float = ..., lrCheck: Optional[float] = ..., fillHoles: bool = ...) -> None: ...
    def compute(self, left: Array, right: Array) -> npt.NDArray[np.float32]: ...

class DISOpticalFlow:
    """Dense inverse search with OpenCV's presets; calc() gives an H x W x 2 float32 flow."""
    def calc(self, I0: Array, I1: Array, flow: None = ...) -> npt.NDArray[np.float32]: ...
    def getFinestScale(self) -> int: ...
    def setFinestScale(self, v: int) -> None: ...
    def getPatchSize(self) -> int: ...
    def setPatchSize(self, v: int) -> None: ...
    def getPatchStride(self) -> int: ...
    def setPatchStride(self, v: int) -> None: ...
    def getGradientDescentIterations(self) -> int: ...
    def setGradientDescentIterations(self, v: int) -> None: ...
    def getVariationalRefinementIterations(self) -> int: ...
    def setVariationalRefinementIterations(self, v: int) -> None: ...
    def getVariationalRefinementAlpha(self) -> float: ...
    def setVariationalRefinementAlpha(self, v: float) -> None: ...
    def getVariationalRefinementGamma(self) -> float: ...
    def setVariationalRefinementGamma(self, v: float) -> None: ...
    def getVariationalRefinementEpsilon(self) -> float: ...
    def setVariationalRefinementEpsilon(self, v: float) -> None: ...
    def getVariationalRefinementDelta(self) -> float: ...
    def setVariationalRefinementDelta(self, v: float) -> None: ...
    def getDamping(self) -> float: ...
    def setDamping(self, v: float) -> None: ...

class Image:
    """An image held on the GPU."""
    @property
    def shape(self) -> list[int]: ...
    def download(self) -> Array: ...

class Recording:
    """Operations chained into one submission; `timings` after it ran."""
    timings: list[Tuple[str, float]]
    def __enter__(self) -> "Recording": ...
    def __exit__(self, exc_type: Any = ..., _exc: Any = ..., _tb: Any = ...) -> bool: ...
    def submit(self) -> list[Tuple[str, float]]: ...
    def GaussianBlur(self, src: Image, ksize: Tuple[int, int], sigmaX: float, sigmaY: float = ..., borderType: int = ...) -> Image: ...
    def medianBlur(self, src: Image, ksize: int) -> Image: ...
    def Sobel(self, src: Image, dx: int, dy: int, ksize: int = ..., scale: float = ..., delta: float = ..., borderType: int = ...) -> Image: ...
    def Canny(self, image: Image, threshold1: float, threshold2: float, apertureSize: int = ..., L2gradient: bool = ...) -> Image: ...
    def pyrDown(self, src: Image, borderType: int = ...) -> Image: ...
    def bilateralFilter(self, src: Image, d: int, sigmaColor: float, sigmaSpace: float, borderType: int = ...) -> Image: ...
    def pyrUp(self, src: Image) -> Image: ...
    def resize(self, src: Image, dsize: Tuple[int, int], interpolation: int = ...) -> Image: ...
    def warpAffine(self, src: Image, M: Sequence[Sequence[float]], dsize: Tuple[int, int], flags: int = ..., borderMode: int = ..., borderValue: float = ...) -> Image: ...

class Gpu:
    """A GPU context (the best adapter, else lavapipe)."""
    def __init__(self) -> None: ...
    @property
    def adapter(self) -> str: ...
    def info(self) -> dict[str, Any]: ...
    def upload(self, array: Array) -> Image: ...
    def record(self) -> Recording: ...

def sepFilter2D(src: Array, ddepth: int, kernelX: Array, kernelY: Array, dst: Optional[Array] = ..., anchor: Tuple[int, int] = ..., delta: float = ..., borderType: int = ...) -> Array:
    """cv2.sepFilter2D (1D kernels of odd length up to 31)."""
def buildPyramid(src: Array, maxlevel: int, dst: Optional[Array] = ..., borderType: int = ...) -> list[Array]:
    """cv2.buildPyramid: [src, pyrDown(src), ...], in one submission."""
def cornerMinEigenVal(src: Array, blockSize: int, dst: Optional[Array] = ..., ksize: int = ...) -> npt.NDArray[np.float32]:
    """cv2.cornerMinEigenVal (ksize 3)."""
def cornerHarris(src: Array, blockSize: int, ksize: int, k: float, dst: Optional[Array] = ...) -> npt.NDArray[np.float32]:
    """cv2.cornerHarris (ksize 3)."""
def fft2(a: Array) -> npt.NDArray[np.complex64]:
    """numpy.fft.fft2 of a real grey image."""
def rfft2(a: Array) -> npt.NDArray[np.complex64]:
    """numpy.fft.rfft2 of a real grey image."""
def findHomography(srcPoints: Array, dstPoints: Array, method: int = ..., ransacReprojThreshold: float = ..., mask: None = ..., maxIters: int = ..., confidence: float = ...) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
    """cv2.findHomography (all points, RANSAC = 8, or USAC_DEFAULT = 32: LO-RANSAC, USAC_MAGSAC = 38: MAGSAC++): (H, inlier mask)."""
def findFundamentalMat(points1: Array, points2: Array, method: int = ..., ransacReprojThreshold: float = ..., confidence: float = ..., maxIters: int = ..., mask: None = ...) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
    """cv2.findFundamentalMat (FM_7POINT, FM_8POINT, FM_LMEDS, FM_RANSAC as cv2 chooses them; USAC_DEFAULT = 32: FM_RANSAC as LO-RANSAC, USAC_MAGSAC = 38: as MAGSAC++): (F, inlier mask)."""
def findEssentialMat(points1: Array, points2: Array, cameraMatrix: Array, method: int = ..., prob: float = ..., threshold: float = ..., maxIters: int = ..., mask: None = ...) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
    """cv2.findEssentialMat (RANSAC over 5-point models, Sampson error; USAC_DEFAULT = 32: LO-RANSAC, USAC_MAGSAC = 38: MAGSAC++): (E, inlier mask)."""
def recoverPose(E: Array, points1: Array, points2: Array, cameraMatrix: Array, R: None = ..., t: None = ..., mask: Optional[Array] = ...) -> Tuple[int, npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
    """cv2.recoverPose: (pairs in front, R, t 3x1, mask)."""
def computeCorrespondEpilines(points: Array, whichImage: int, F: Array, lines: None = ...) -> npt.NDArray[np.floating]:
    """cv2.computeCorrespondEpilines: N x 1 x 3 lines (a, b, c), a^2 + b^2 = 1."""
def DISOpticalFlow_create(preset: int = ...) -> DISOpticalFlow:
    """cv2.DISOpticalFlow_create: 0 ultrafast, 1 fast (the default), 2 medium."""
def denseOpticalFlow(prev: Array, next: Array, levels: Optional[int] = ..., winSize: int = ..., iters: int = ...) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
    """gpucv's dense pyramidal LK: (H x W x 2 flow, H x W confidence)."""
def dft(src: npt.NDArray[np.float32], dst: Optional[Array] = ..., flags: int = ..., nonzeroRows: int = ...) -> npt.NDArray[np.float32]:
    """cv2.dft: real H x W or complex H x W x 2 float32; DFT_COMPLEX_OUTPUT, CCS otherwise."""
def idft(src: npt.NDArray[np.float32], dst: Optional[Array] = ..., flags: int = ..., nonzeroRows: int = ...) -> npt.NDArray[np.float32]:
    """cv2.idft (unscaled unless DFT_SCALE)."""
def hybridImage(low: Array, high: Array, lowSigma: float = ..., highSigma: float = ...) -> npt.NDArray[np.float32]:
    """gpucv's hybrid image of two grey images of one size."""
def logSpectrum(src: Array) -> npt.NDArray[np.float32]:
    """gpucv's centred log(1 + |fft2|) of a grey image."""
def phaseSpectrum(src: Array) -> npt.NDArray[np.float32]:
    """gpucv's centred phase of fft2 of a grey image, radians."""
def remap(src: Array, map1: npt.NDArray[np.float32], map2: Optional[npt.NDArray[np.float32]], interpolation: int, dst: Optional[Array] = ..., borderMode: int = ..., borderValue: float = ...) -> Array:
    """cv2.remap with float32 maps (two H x W, or one H x W x 2)."""
def undistort(src: Array, cameraMatrix: Array, distCoeffs: Optional[Array], dst: Optional[Array] = ..., newCameraMatrix: Optional[Array] = ...) -> Array:
    """cv2.undistort (bilinear, black outside)."""
def undistortRectify(src: Array, cameraMatrix: Array, distCoeffs: Optional[Array], R: Optional[Array], newCameraMatrix: Array, size: Tuple[int, int], interpolation: int = ...) -> Array:
    """cv2.initUndistortRectifyMap + cv2.remap in one GPU step."""
def stereoRectify(cameraMatrix1: Array, distCoeffs1: Optional[Array], cameraMatrix2: Array, distCoeffs2: Optional[Array], imageSize: Tuple[int, int], R: Array, T: Array, R1: Optional[Array] = ..., R2: Optional[Array] = ..., P1: Optional[Array] = ..., P2: Optional[Array] = ..., Q: Optional[Array] = ..., flags: int = ..., alpha: float = ..., newImageSize: Tuple[int, int] = ...) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64], None, None]:
    """cv2.stereoRectify with its defaults: (R1, R2, P1, P2, Q, None, None)."""
def pyramidBlend(a: Array, b: Array, mask: Array, levels: int = ..., borderType: int = ...) -> Array:
    """gpucv's Laplacian-pyramid blend of a and b under a grey mask (weight of a)."""
def disparityToDepth(disparity: Array, focal: float, baseline: float, doffs: float = ...) -> npt.NDArray[np.float32]:
    """gpucv's Z = focal * baseline / (d + doffs), +inf where invalid."""
def flowToColor(flow: npt.NDArray[np.float32], maxRadius: Optional[float] = ...) -> npt.NDArray[np.uint8]:
    """gpucv's Middlebury colour coding of a flow field: H x W x 3 uint8 BGR."""
def readOpticalFlow(path: str) -> npt.NDArray[np.float32]:
    """cv2.readOpticalFlow: a Middlebury .flo file as H x W x 2 float32."""
def writeOpticalFlow(path: str, flow: npt.NDArray[np.float32]) -> bool:
    """cv2.writeOpticalFlow, atomically; raises OSError on failure."""

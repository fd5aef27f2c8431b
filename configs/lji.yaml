# Settings of the collocated LJI homotopy (nhplan settings lji prints all of them).
N: 100
degree: 3            # Gauss-Legendre nodes per interval; controls of degree 2
nodes: legendre
inverse: slji        # the paper's specific inverse Q = A^T A, S = A^T B, R = B^T B
formulation: discrete
step: 1.0            # gamma * dtheta: Newton-like
tol: 1e-10
max_iter: 50

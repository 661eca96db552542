import math
d=[0.1273,0,0,0.163941,0.1157,0.0922]; a=[0,-0.612,-0.5723,0,0,0]; al=[math.pi/2,0,0,math.pi/2,-math.pi/2,0]
qd=[x*math.pi/180 for x in (120,120,180,180,180,180)]
def mm(A,B): return [[sum(A[i][k]*B[k][j] for k in range(len(B))) for j in range(len(B[0]))] for i in range(len(A))]
def fk(q):
    T=[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]
    for i in range(6):
        ct,st,ca,sa=math.cos(q[i]),math.sin(q[i]),math.cos(al[i]),math.sin(al[i])
        A=[[ct,-st*ca,st*sa,a[i]*ct],[st,ct*ca,-ct*sa,a[i]*st],[0,sa,ca,d[i]],[0,0,0,1]]
        T=mm(T,A)
    return [T[0][3],T[1][3],T[2][3]]
def jac(q,eps=1e-6):
    J=[[0]*6 for _ in range(3)]
    for j in range(6):
        qp=list(q);qm=list(q);qp[j]+=eps;qm[j]-=eps
        p=fk(qp);m=fk(qm)
        for r in range(3): J[r][j]=(p[r]-m[r])/(2*eps)
    return J
def det3(M): return (M[0][0]*(M[1][1]*M[2][2]-M[1][2]*M[2][1])-M[0][1]*(M[1][0]*M[2][2]-M[1][2]*M[2][0])+M[0][2]*(M[1][0]*M[2][1]-M[1][1]*M[2][0]))
def gram(J): return [[sum(J[i][k]*J[j][k] for k in range(6)) for j in range(3)] for i in range(3)]
def e2(M): return M[0][0]*M[1][1]-M[0][1]**2+M[0][0]*M[2][2]-M[0][2]**2+M[1][1]*M[2][2]-M[1][2]**2
def eig3(M):
    # symmetric 3x3 eigenvalues (trig method)
    p1=M[0][1]**2+M[0][2]**2+M[1][2]**2; q=(M[0][0]+M[1][1]+M[2][2])/3
    p2=(M[0][0]-q)**2+(M[1][1]-q)**2+(M[2][2]-q)**2+2*p1; p=math.sqrt(p2/6)
    B=[[(M[i][j]-(q if i==j else 0))/p for j in range(3)] for i in range(3)]
    r=max(-1,min(1,det3(B)/2)); phi=math.acos(r)/3
    l1=q+2*p*math.cos(phi); l3=q+2*p*math.cos(phi+2*math.pi/3); return sorted([l1,3*q-l1-l3,l3])
def h(q):
    M=gram(jac(q)); return det3(M)/e2(M)
def inv3(M):
    D=det3(M); C=[[0]*3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            m=[[M[r][c] for c in range(3) if c!=j] for r in range(3) if r!=i]
            C[j][i]=((-1)**(i+j))*(m[0][0]*m[1][1]-m[0][1]*m[1][0])/D
    return C
def report(q):
    J=jac(q);M=gram(J);ev=eig3(M);hv=h(q)
    E=1e-4
    g=[(h([q[k]+(E if k==j else 0) for k in range(6)])-h([q[k]-(E if k==j else 0) for k in range(6)]))/(2*E) for j in range(6)]
    z=[sum(J[r][j]*g[j] for j in range(6)) for r in range(3)]
    Mi=inv3(M); x=[sum(Mi[r][c]*z[c] for c in range(3)) for r in range(3)]
    tau=math.sqrt(sum(t*t for t in x)); zMz=sum(z[r]*x[r] for r in range(3)); gn2=sum(t*t for t in g)
    nu=math.sqrt(max(0,gn2-zMz))
    # crude Hessian norm via FD (Frobenius)
    E2=2e-3; H=0
    for i in range(6):
        for j in range(6):
            def hh(si,sj):
                qq=list(q); qq[i]+=si*E2; qq[j]+=sj*E2; return h(qq)
            Hij=(hh(1,1)-hh(1,-1)-hh(-1,1)+hh(-1,-1))/(4*E2*E2); H+=Hij*Hij
    print("q",q); print(" sigma_min %.4f sigma2 %.4f sigma_max %.4f  h %.5f  h/sig^2 %.3f"%(math.sqrt(ev[0]),math.sqrt(ev[1]),math.sqrt(ev[2]),hv,hv/ev[0]))
    print(" |grad h| %.4f |grad h|_1 %.4f  tau=|M^-1 J grad h| %.4f  nu=|P_N grad h| %.4f  ||D2h||_F~ %.3f"%(math.sqrt(gn2),sum(abs(t) for t in g),tau,nu,math.sqrt(H)))
report([0.316735,-0.935941,-1.026553,0.803674,-0.819475,-0.229769])
report([0.3,-1.0,-1.2,0.6,-0.8,0])
report([0.0,-1.0,0.4,0.3,-0.5,0])
report([0.0,-0.3,0.15,0.3,-0.5,0])
report([0.0,-1.2,1.7,0.3,-0.5,0])
